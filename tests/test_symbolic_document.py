"""The committed derivation document is up to date and complete."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from canav_verify.errors import ArgumentError
from canav_verify.symbolic.document import render_derivation, write_derivation

COMMITTED = Path(__file__).resolve().parents[1] / "symbolic" / "derivation.md"


@pytest.fixture(scope="module")
def text():
    return render_derivation()


def test_committed_document_is_up_to_date(text):
    assert COMMITTED.exists(), "run: python -c 'from canav_verify.symbolic.document import " \
                               "write_derivation; write_derivation(\"symbolic\")'"
    assert COMMITTED.read_text(encoding="utf-8") == text, \
        "symbolic/derivation.md is stale: regenerate it with write_derivation('symbolic')"


def test_document_has_a_section_and_a_verdict_per_equation(text):
    for eq in ("eq 15", "eq 18", "eq 20", "eq 28", "eq 29", "eq 30", "eq 31", "eq 34",
               "eq 38", "eq 39", "eq 40", "eqs 41-42", "eq 43", "eq 47"):
        assert f"As printed ({eq})" in text, eq
    assert text.count("**Check (") >= 18
    assert "fails.**" in text and "Counterexample" in text
    assert "seconds" not in text and " s)" not in text  # no timings


def test_write_derivation_is_atomic_and_returns_the_path(tmp_path, text):
    out = write_derivation(tmp_path / "sub")
    assert out == tmp_path / "sub" / "derivation.md"
    assert out.read_text(encoding="utf-8") == text
    assert [p.name for p in out.parent.iterdir()] == ["derivation.md"]
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask  # not mkstemp's 0600
    (tmp_path / "file").write_text("x")
    with pytest.raises(ArgumentError, match="^out_dir"):
        write_derivation(tmp_path / "file")
    with pytest.raises(ArgumentError, match="^n_robots"):
        render_derivation(n_robots=0)
