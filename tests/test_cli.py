"""The ``canav`` command line: exit codes, one-line errors, no partial output (DESIGN 3.5)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import tomli_w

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
    assert r.returncode == 1, r.stderr  # kappa = 4 is far below T: not certified
    cert = json.loads((out / "certificate.json").read_text())
    assert cert["schema"] == "canav-certificate/1" and cert["verdict"] == "fails"
    assert "Lemma 4" in r.stdout
    r2 = run("check", str(out / "certificate.json"))
    assert r2.returncode == 0, r2.stdout + r2.stderr
    assert "check passed" in r2.stdout
    cert["conditions"]["lemma4"]["verdict"] = "holds"
    (out / "bad.json").write_text(json.dumps(cert))
    r3 = run("check", str(out / "bad.json"))
    assert r3.returncode == 1 and "lemma4:verdict" in r3.stdout


def test_certify_json_on_stdout(tmp_path):
    r = run("certify", "ref-one-robot-empty", "--json", "--budget-s", "10", "--max-boxes", "500")
    assert r.returncode == 1
    assert json.loads(r.stdout)["schema"] == "canav-certificate/1"


def test_check_unreadable_certificate_exits_2(tmp_path):
    p = tmp_path / "x.json"
    p.write_text("{not json")
    r = run("check", str(p))
    assert r.returncode == 2 and "not valid JSON" in r.stderr and "Traceback" not in r.stderr


def test_sweep_bad_parameter_exits_2(tmp_path):
    r = run("sweep", "ref-one-robot-empty", "--param", "bogus=1:2:2", "--out", str(tmp_path))
    assert r.returncode == 2 and "bogus" in r.stderr
