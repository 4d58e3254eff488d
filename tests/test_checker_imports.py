"""The checker shares no code path with the engine: nothing under ``canav_verify/checker/``
imports the bound engine, its regions, its mean-value forms, its interval arithmetic or its code
generation, directly or through anything it imports, even while it checks a certificate."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = ("canav_verify.bounds.engine", "canav_verify.bounds.centered",
             "canav_verify.bounds.region", "canav_verify.intervals.arith",
             "canav_verify.intervals._codegen")

PROBE = f"""
import json, sys
from canav_verify.checker import check_certificate
data = json.loads(open({str(ROOT / "certificates" / "ref-one-robot-empty" / "certificate.json")!r}).read())
assert check_certificate(data).ok
print(json.dumps(sorted(m for m in sys.modules if m.startswith("canav_verify"))))
"""


def test_checking_a_certificate_loads_none_of_the_engine():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout
    loaded = set(eval(out.strip().splitlines()[-1]))  # noqa: S307 - our own JSON list
    assert "canav_verify.checker.leaf_replay" in loaded  # the probe did check
    assert not loaded & set(FORBIDDEN), sorted(loaded & set(FORBIDDEN))
    # no engine-side package is imported at all (their __init__ pulls the engine in)
    assert not [m for m in loaded if m.startswith(("canav_verify.bounds",
                                                    "canav_verify.intervals"))]


def test_no_module_of_the_checker_names_the_engine():
    for path in (ROOT / "canav_verify" / "checker").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            bad = [n for n in names if n.startswith(("canav_verify.bounds",
                                                     "canav_verify.intervals"))]
            assert not bad, (path.name, bad)
