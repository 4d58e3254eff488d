"""The ``canav`` command line: exit codes, one-line errors, no partial output (DESIGN 3.5)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import tomli_w
from test_cli_hostile import invoke

from canav_verify import __version__
from canav_verify.scenarios import list_scenarios, load_scenario


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "canav_verify.cli", *args],
        capture_output=True, text=True, cwd=cwd, timeout=120,
    )


def test_version():
    r = run("--version")
    assert r.returncode == 0
    assert __version__ in r.stdout


def test_scenarios_lists_every_bundled_scenario():
    r = run("scenarios")
    assert r.returncode == 0
    for name in list_scenarios():
        assert name in r.stdout


@pytest.mark.parametrize("name", list_scenarios())
def test_validate_passes_every_bundled_scenario(name):
    r = run("validate", name, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["valid"] is True
    assert all(a["passed"] is not False for a in out["assumptions"])


def test_init_writes_scenario_and_refuses_overwrite(tmp_path):
    r = run("init", "paper-fig3", "--out", str(tmp_path / "w.toml"))
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "w.toml").read_text()
    assert "threshold_db = 17.0" in text and "# " in text  # comments kept
    r2 = run("init", "paper-fig3", "--out", str(tmp_path / "w.toml"))
    assert r2.returncode == 2
    assert r2.stderr.count("\n") == 1 and "--force" in r2.stderr


def test_init_unknown_scenario(tmp_path):
    r = run("init", "no-such", "--out", str(tmp_path / "w.toml"))
    assert r.returncode == 2
    assert "unknown scenario 'no-such'" in r.stderr
    assert not (tmp_path / "w.toml").exists()


BAD = [
    ("robots", 1, "radius", -2.0, "robots[1].radius: must be > 0, got -2"),
    ("sensing", None, "r_s", 100.0, "sensing.r_s: must be < workspace.radius"),
    ("objective", None, "d", 1.0, "objective.d: d for robots"),
    ("channel", None, "receiver", "carrier-pigeon", "channel.receiver: must be one of"),
]


@pytest.mark.parametrize("section,index,key,value,expect", BAD)
def test_validate_bad_input_one_line_exit_2(tmp_path, section, index, key, value, expect):
    data = load_scenario("ref-two-robots-one-obstacle").to_dict()
    target = data[section][index] if index is not None else data[section]
    target[key] = value
    p = tmp_path / "bad.toml"
    p.write_text(tomli_w.dumps(data))
    before = set(tmp_path.iterdir())
    r = run("validate", str(p))
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert expect in r.stderr
    assert r.stdout == ""
    assert set(tmp_path.iterdir()) == before


def test_validate_missing_file():
    r = run("validate", "/nonexistent/file.toml")
    assert r.returncode == 2
    assert "cannot read" in r.stderr and "Traceback" not in r.stderr


def test_validate_failing_assumption_exits_1(tmp_path):
    data = load_scenario("ref-two-robots-one-obstacle").to_dict()
    # move the obstacle close to the target region: valid file, Lemma 5's assumption fails
    data["obstacles"][0]["center"] = [6.0, 6.5]
    p = tmp_path / "w.toml"
    p.write_text(tomli_w.dumps(data))
    r = run("validate", str(p), "--json")
    assert r.returncode == 1, r.stderr
    out = json.loads(r.stdout)
    failed = [a["name"] for a in out["assumptions"] if a["passed"] is False]
    assert failed == ["lemma5-target-distance"]


def test_usage_error_exit_2():
    r = run("validate")
    assert r.returncode == 2
    assert "Traceback" not in r.stderr


def test_schema_command_prints_json_schema():
    r = run("schema", "workspace")
    assert r.returncode == 0
    schema = json.loads(r.stdout)
    assert "properties" in schema and "robots" in schema["properties"]


def test_certify_writes_certificate_and_check_passes(tmp_path):
    out = tmp_path / "c"
    r = run("certify", "ref-one-robot-empty", "--out", str(out), "--budget-s", "20",
            "--max-boxes", "2000", "--no-report")
    # kappa = 4 is far below T (Lemma 4 fails), but phi is proved a navigation function and the
    # target is static: certified through the navigation route, exit 0
    assert r.returncode == 0, r.stderr
    cert = json.loads((out / "certificate.json").read_text())
    assert cert["schema"] == "canav-certificate/1" and cert["verdict"] == "holds"
    assert cert["route"] == "navigation" and cert["conditions"]["lemma4"]["verdict"] == "fails"
    assert r.stdout.startswith("navigation function certified") and "Lemma 4" in r.stdout
    r2 = run("check", str(out / "certificate.json"))
    assert r2.returncode == 0, r2.stdout + r2.stderr
    assert "check passed" in r2.stdout
    cert["conditions"]["lemma4"]["verdict"] = "holds"
    (out / "bad.json").write_text(json.dumps(cert))
    r3 = run("check", str(out / "bad.json"))
    assert r3.returncode == 1 and "lemma4:verdict" in r3.stdout


def test_certify_json_on_stdout(tmp_path):
    r = run("certify", "ref-one-robot-empty", "--json", "--budget-s", "10", "--max-boxes", "500")
    cert = json.loads(r.stdout)
    assert cert["schema"] == "canav-certificate/1"
    assert r.returncode == (0 if cert["certified"] else 1)


def test_find_kappa_bad_range_exits_2_with_one_line(tmp_path):
    for bad in ("5:1", "0:3", "abc", "1:inf"):
        r = run("certify", "ref-one-robot-empty", "--find-kappa", bad, "--out", str(tmp_path / "o"))
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--find-kappa" in r.stderr
        assert not (tmp_path / "o").exists()


def test_check_unreadable_certificate_exits_2(tmp_path):
    p = tmp_path / "x.json"
    p.write_text("{not json")
    r = run("check", str(p))
    assert r.returncode == 2 and "not valid JSON" in r.stderr and "Traceback" not in r.stderr


def test_sweep_bad_parameter_exits_2(tmp_path):
    r = run("sweep", "ref-one-robot-empty", "--param", "bogus=1:2:2", "--out", str(tmp_path))
    assert r.returncode == 2 and "bogus" in r.stderr


def test_check_of_something_that_is_not_a_certificate_exits_2(tmp_path):
    p = tmp_path / "c.json"
    p.write_text("{}")
    code, out, err = invoke(["check", str(p)])
    assert code == 2 and out == ""
    assert err.startswith("canav: error: certificate ") and err.count("\n") == 1
    assert "not a canav-certificate/1 certificate" in err


def test_a_workspace_with_a_bom_validates(tmp_path):
    p = tmp_path / "w.toml"
    p.write_bytes(b"\xef\xbb\xbf" + tomli_w.dumps(load_scenario("ref-one-robot-empty").to_dict())
                  .encode())
    r = run("validate", str(p), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["valid"] is True


def test_certify_of_an_unknown_name_lists_the_bundled_scenarios():
    code, _, err = invoke(["certify", "paper-fig9"])
    assert code == 2 and err.count("\n") == 1
    assert "no such file or bundled scenario 'paper-fig9'" in err
    assert all(name in err for name in list_scenarios())


def test_usage_errors_are_one_line_with_a_pointer_to_help():
    for args in (["validate"], ["certify", "x", "--bogus"], ["report", "c.json", "--format", "x"]):
        code, _, err = invoke(args)
        assert code == 2 and err.count("\n") == 1, err
        assert err.startswith("canav: error: ") and "--help')" in err


def test_quiet_prints_nothing(tmp_path):
    assert invoke(["validate", "ref-one-robot-empty", "--quiet"]) == (0, "", "")
    assert invoke(["scenarios", "-q"]) == (0, "", "")
    assert invoke(["scenarios"])[1].count("\n") == len(list_scenarios())


def test_the_effective_workspace_summary_names_r_prime_and_every_disc(capsys):
    from pathlib import Path

    from canav_verify.cli import _print_effective

    cert = Path(__file__).resolve().parents[1] / "certificates" / "paper-fig5" / "certificate.json"
    eff = json.loads(cert.read_text())["effective_workspace"]
    assert eff["virtual_obstacles"]  # paper-fig5 has virtual obstacles (fading holes)
    _print_effective(eff)
    out = capsys.readouterr().out
    assert f"R' = {eff['radius']:.6g} m" in out
    assert f"{len(eff['virtual_obstacles'])} virtual" in out
    for o in eff["obstacles"]:
        assert f"({o['center'][0]:.4g}, {o['center'][1]:.4g})" in out
    assert out.count("virtual (") == len(eff["virtual_obstacles"])


@pytest.mark.slow
def test_channel_prints_r_prime_and_each_obstacle_disc(tmp_path):
    r = run("channel", "paper-fig5", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    eff = json.loads((tmp_path / "effective_workspace.json").read_text())
    assert eff["virtual_obstacles"]  # paper-fig5 has virtual obstacles (fading holes)
    assert f"R' = {eff['radius']:.6g} m" in r.stdout
    assert f"{len(eff['virtual_obstacles'])} virtual" in r.stdout
    for o in eff["obstacles"]:
        assert f"({o['center'][0]:.4g}, {o['center'][1]:.4g})" in r.stdout
    assert r.stdout.count("virtual (") == len(eff["virtual_obstacles"])
    r2 = run("channel", "paper-fig5", "--out", str(tmp_path), "--json")
    assert json.loads(r2.stdout) == eff


def test_report_refuses_a_folder_of_another_certificate_and_verify_checks_hashes(tmp_path):
    import hashlib
    import shutil
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "certificates"
    a, b = root / "ref-one-robot-empty" / "certificate.json", root / "paper-fig3" / "certificate.json"
    shutil.copy(b, tmp_path / "certificate.json")
    code, _, err = invoke(["report", str(a), "--out", str(tmp_path)])
    assert code == 2 and "holds another certificate.json" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["certificate.json"]
    sha_b = hashlib.sha256(b.read_bytes()).hexdigest()
    (tmp_path / "report.html").write_text(
        f'<meta name="canav-certificate-sha256" content="{sha_b}">')
    code, out, err = invoke(["report", str(tmp_path / "certificate.json"), "--verify"])
    assert code == 0, out + err
    code, out, _ = invoke(["report", str(a), "--out", str(tmp_path), "--verify", "--json"])
    assert code == 1 and json.loads(out)["ok"] is False
