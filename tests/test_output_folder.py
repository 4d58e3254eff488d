"""One consistent output folder (issue 20 item 3): certify stages its folder and renames it into
place; every report records the SHA-256 of its certificate, and mismatches are refused."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from canav_verify._io import staged_folder
from canav_verify.certificates.bundled import bundled_names
from canav_verify.errors import CanavError
from canav_verify.report.render import folder_mismatch, recorded_sha256

ROOT = Path(__file__).resolve().parents[1]


def _write_run(folder: Path, tag: str) -> str:
    """A fake certify output: a certificate and a report recording its hash."""
    cert = json.dumps({"run": tag}).encode()
    sha = hashlib.sha256(cert).hexdigest()
    (folder / "certificate.json").write_bytes(cert)
    (folder / "report.html").write_text(
        f'<head><meta name="canav-certificate-sha256" content="{sha}"></head>')
    return sha


def test_the_folder_appears_only_when_complete(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as tmp:
        _write_run(tmp, "a")
        assert not out.exists() and tmp.parent == tmp_path and tmp.name.startswith(".out.tmp-")
    assert sorted(p.name for p in out.iterdir()) == ["certificate.json", "report.html"]
    assert folder_mismatch(out) is None
    assert list(tmp_path.iterdir()) == [out]  # no temporary folder left
    mode = stat.S_IMODE(out.stat().st_mode)
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o777 & ~umask  # not mkdtemp's 0700


def test_a_failed_run_leaves_the_previous_folder(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as tmp:
        sha_a = _write_run(tmp, "a")
    with pytest.raises(RuntimeError), staged_folder(out) as tmp:
        _write_run(tmp, "b")
        raise RuntimeError("killed during the report phase")
    assert recorded_sha256(out / "report.html") == sha_a and folder_mismatch(out) is None
    assert list(tmp_path.iterdir()) == [out]


def test_a_new_run_replaces_the_whole_folder(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as tmp:
        _write_run(tmp, "a")
        (tmp / "report.pdf").write_bytes(b"%PDF of run a")
    with staged_folder(out) as tmp:
        sha_b = _write_run(tmp, "b")
    assert not (out / "report.pdf").exists()  # nothing of run a survives beside run b
    assert recorded_sha256(out / "report.html") == sha_b and folder_mismatch(out) is None


def test_a_symlink_to_a_folder_keeps_pointing_at_the_new_run(tmp_path):
    real, link = tmp_path / "real", tmp_path / "link"
    with staged_folder(real) as tmp:
        _write_run(tmp, "a")
    link.symlink_to(real)
    with staged_folder(link) as tmp:
        sha_b = _write_run(tmp, "b")
    assert link.is_symlink() and recorded_sha256(link / "report.html") == sha_b
    assert folder_mismatch(link) is None


def test_a_folder_with_other_files_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(CanavError, match="notes.txt"), staged_folder(out):
        pass
    assert (out / "notes.txt").read_text() == "mine"


def test_mismatched_reports_are_detected(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    _write_run(a, "a")
    _write_run(b, "b")
    assert folder_mismatch(a) is None
    (a / "report.html").write_bytes((b / "report.html").read_bytes())  # the mixed folder
    assert "report.html renders the certificate with SHA-256" in folder_mismatch(a)
    (a / "report.html").write_text("<head></head>")
    assert "(not recorded)" in folder_mismatch(a)


@pytest.mark.parametrize("name", bundled_names())
def test_committed_reports_render_their_certificates(name):
    """Fails until the reports are regenerated (python -m canav_verify.report.bundled)."""
    why = folder_mismatch(ROOT / "reports" / name,
                          ROOT / "certificates" / name / "certificate.json")
    assert why is None, why


# ------------------------------------------------------------- the real command, concurrently
def _certify(out: Path, seed: int, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "canav_verify.cli", "certify", "ref-one-robot-empty", "--out",
         str(out), "--max-boxes", "400", "--budget-s", "30", "--seed", str(seed), "-q"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def _finish(proc) -> tuple[int, str]:
    """Wait for ``proc``, close its pipes: (exit code, stderr)."""
    _, err = proc.communicate(timeout=600)
    return proc.returncode, err


def _consistent(out: Path) -> bytes:
    assert sorted(p.name for p in out.iterdir()) == ["certificate.json", "report.html",
                                                     "report.pdf"]
    assert folder_mismatch(out) is None
    return (out / "certificate.json").read_bytes()


@pytest.mark.slow
def test_two_certify_runs_at_once_leave_one_consistent_folder(tmp_path):
    out = tmp_path / "out"
    runs = [_finish(p) for p in [_certify(out, 0), _certify(out, 1)]]
    # 0 (certified through NF) or 1 (not certified, e.g. when the 30 s cap stops NF): the
    # verdict is not what this test is about, a finished run is
    assert all(code in (0, 1) for code, _ in runs), runs
    _consistent(out)
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_a_kill_during_the_report_phase_keeps_the_previous_folder(tmp_path, sig):
    out = tmp_path / "out"
    code, err = _finish(_certify(out, 0))
    assert code in (0, 1), err  # finished (certified or not)
    before = _consistent(out)
    second = _certify(out, 1)
    deadline = time.monotonic() + 600
    while not any((p / "certificate.json").exists() for p in tmp_path.glob(".out.tmp-*")):
        assert second.poll() is None and time.monotonic() < deadline, "no report phase seen"
        time.sleep(0.05)
    second.send_signal(sig)  # the certificate is staged, the reports are being rendered
    code, err = _finish(second)
    assert code == (-sig if sig == signal.SIGKILL else 128 + sig), err
    assert _consistent(out) == before
    if sig == signal.SIGTERM:  # unwinds: the staged folder is removed
        assert [p.name for p in tmp_path.iterdir()] == ["out"]
