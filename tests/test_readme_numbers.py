"""Every number the README quotes from a committed certificate agrees with the certificate
(issue 19 item 4).

Convention: a quoted number is a code span followed at once by a marker naming the certificate
and the field, a ``/``-separated path into ``certificate.json``::

    `T` in `[198.1, 200.2]`<!-- cert: ref-one-robot-certified conditions/lemma4/T_eq32 -->

* a bracket (a field with ``lower`` and ``upper``, or a list of two numbers) is quoted as
  ``[a, b]`` (or ``(a, b]``): it must enclose the certificate's bracket, each side the
  certificate's rounded outward to the digits shown (within one unit of its last digit, and
  2 % of the bracket's scale);
* a single number must be the field's value rounded to the digits shown (``247,907`` for an
  integer, ``17.8%`` for a fraction ``0.178``).

The marker is an HTML comment, so the rendered README does not show it. In the "What it found"
section every bracket ``[a, b]`` of numbers in a code span must carry a marker: a bracket typed
by hand and left unmarked fails (a half-open ``(a, b]`` from a run that no committed certificate
records, such as a ``--find-kappa`` bracket, is exempt).
"""

from __future__ import annotations

import json
import math
import os
import re
from decimal import Decimal
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = Path(os.environ.get("CANAV_README", ROOT / "README.md"))  # a draft can be tested
MARKED = re.compile(r"`([^`]+)`<!-- cert: ([\w.-]+) ([^ ]+) -->")
BRACKET = re.compile(r"^[\[(]\s*(-?[\d.,]+(?:e[+-]?\d+)?)\s*,\s*(-?[\d.,]+(?:e[+-]?\d+)?)\s*[\])]$")
NUMBER = re.compile(r"^-?[\d,]*\.?\d+(?:e[+-]?\d+)?%?$")
SECTION = "## What it found"


def _field(cert: dict, path: str):
    v = cert
    for key in path.split("/"):
        v = v[int(key)] if isinstance(v, list) else v[key]
    return v


def _sides(v) -> tuple[float, float]:
    if isinstance(v, dict):
        return float(v["lower"]), float(v["upper"])
    lo, hi = v
    return float(lo), float(hi)


def _dec(s: str) -> Decimal:
    return Decimal(s.replace(",", ""))


def check_quote(text: str, value) -> str | None:
    """Why ``text`` (a quoted code span) does not state ``value`` (``None``: it does)."""
    m = BRACKET.match(text.strip())
    if m:
        lo, hi = _sides(value)
        plo, phi = _dec(m.group(1)), _dec(m.group(2))
        if not (plo <= Decimal(lo) and Decimal(hi) <= phi):
            return f"does not enclose the certificate's [{lo!r}, {hi!r}]"
        scale = max(abs(lo), abs(hi))
        for p, v in ((plo, lo), (phi, hi)):
            ulp = float(Decimal(1).scaleb(p.normalize().as_tuple().exponent
                                          if p != 0 else p.as_tuple().exponent))
            if abs(float(p) - v) > min(ulp * 1.000001, 0.02 * scale):
                return (f"side {p} is not the certificate's {v!r} rounded outward to the digits "
                        "shown")
        return None
    if NUMBER.match(text.strip()):
        s = text.strip()
        pct = s.endswith("%")
        digits = s.rstrip("%").replace(",", "")
        v = float(value) * (100 if pct else 1)
        if not math.isfinite(v):
            return f"the certificate's value is {v}"
        d = Decimal(digits)
        ulp = Decimal(1).scaleb(d.as_tuple().exponent)
        if abs(Decimal(v) - d) > ulp / 2 * Decimal("1.000001"):
            return f"the certificate's {v!r} does not round to {s}"
        return None
    return "is neither a number nor a bracket [a, b]"


def _quotes():
    return MARKED.findall(README.read_text(encoding="utf-8"))


def test_known_answers_of_the_checker():
    assert check_quote("[198.1, 200.2]", {"lower": 198.15, "upper": 200.13}) is None
    assert check_quote("[198.3, 200.1]", {"lower": 198.15, "upper": 200.13})  # the old typo
    assert check_quote("[5869, 11036]", [5861.49, 11087.9])  # does not enclose
    assert check_quote("[-0.631, 0.056]", [-0.63098, 0.055345]) is None
    assert check_quote("[-0.631, 0.055]", [-0.63098, 0.055345])  # 0.055 < 0.05535: not outward
    assert check_quote("[-0.7, 0.1]", [-0.63098, 0.055345])  # too few digits to be the quote
    assert check_quote("[5044, 5446]", [5044.8, 5445.03]) is None
    assert check_quote("(1.596, 1.655]", {"lower": 1.5962, "upper": 1.6549}) is None
    assert check_quote("247,907", 247907) is None and check_quote("247,906", 247907)
    assert check_quote("17.8%", 0.17834) is None and check_quote("17.8%", 0.1786)
    assert check_quote("[0, 10]", [-1.0, 9.0])


@pytest.mark.parametrize("text,name,path", _quotes() or [pytest.param(
    "", "", "", marks=pytest.mark.skip(reason="the README marks no quoted number yet"))])
def test_readme_number_matches_its_certificate(text, name, path):
    cert = json.loads((ROOT / "certificates" / name / "certificate.json").read_text())
    try:
        value = _field(cert, path)
    except (KeyError, IndexError, ValueError, TypeError):
        pytest.fail(f"README marks `{text}` with {name} {path}: no such field")
    why = check_quote(text, value)
    assert why is None, f"README quotes `{text}` for {name} {path}: {why}"


def test_every_bracket_the_readme_reports_is_marked():
    text = README.read_text(encoding="utf-8")
    start = text.index(SECTION)
    end = text.find("\n## ", start + len(SECTION))
    section = text[start:end if end > 0 else None]
    spans = re.finditer(r"`([^`]*)`(<!-- cert:)?", section)
    unmarked = [m.group(1) for m in spans if BRACKET.match(m.group(1).strip())
                and m.group(1).strip().startswith("[") and not m.group(2)]
    assert not unmarked, (f"brackets quoted in {SECTION!r} without a <!-- cert: NAME PATH --> "
                          f"marker (see tests/test_readme_numbers.py): {unmarked}")
