"""Tampered certificates are rejected, naming the item; only documented metadata may change.

Findings: every recorded finding is re-derived from the re-checked numbers, so deleting,
adding, altering or reordering one fails (fast, against the committed certificate of
ref-two-robots-one-obstacle). Top-level fields: a change to any field that is not metadata
(:data:`canav_verify.checker.UNCHECKED`) fails the whole check (slow: one check per example).
"""

from __future__ import annotations

import copy
import json
import math
from functools import cache, lru_cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from canav_verify.certificates.conditions import CONDITIONS, Context
from canav_verify.certificates.schema import CertificateModel, FindingModel
from canav_verify.checker import UNCHECKED, check_certificate
from canav_verify.checker.check import _check_findings
from canav_verify.checker.leaf_replay import replay_tree
from canav_verify.checker.rebuilt_regions import quantity_region
from canav_verify.checker.tree_reader import read_tree
from canav_verify.pipeline import prepare
from canav_verify.workspace import Workspace

ROOT = Path(__file__).resolve().parents[1] / "certificates"


@cache
def _data(name: str) -> str:
    return (ROOT / name / "certificate.json").read_text()


def _load(name: str) -> dict:
    return json.loads(_data(name))


@lru_cache(maxsize=1)
def _rederived():
    """The findings the conditions re-derive from the committed certificate (once)."""
    cm = CertificateModel.model_validate(_load("ref-two-robots-one-obstacle"))
    prepared = prepare(Workspace.from_dict(dict(cm.workspace)))
    recorded = {c.KEY: getattr(cm.conditions, c.KEY) for c in CONDITIONS}
    ctx = Context(prepared, cm.quantities, recorded)
    return tuple(f for c in CONDITIONS for f in c.findings(ctx, recorded[c.KEY])), cm.findings


def _verdict(findings) -> list:
    items = []
    _check_findings(findings, _rederived()[0],
                    lambda n, ok, msg="", s=0.0: items.append((n, bool(ok), msg)))
    return items


def test_the_committed_findings_are_re_derived():
    derived, recorded = _rederived()
    assert len(derived) >= 5 and list(derived) == list(recorded)
    n = len(recorded)
    assert _verdict(recorded) == [("findings", True, f"{n} finding(s) re-derived")]


_EDITS = st.sampled_from(["delete", "add", "text", "kind", "witness", "quantities", "swap"])


@settings(max_examples=40, deadline=None)
@given(edit=_EDITS, k=st.integers(0, 4), text=st.text(min_size=1, max_size=30))
def test_any_edit_of_the_findings_is_rejected_with_its_name(edit, k, text):
    found = [f.model_dump() for f in _rederived()[1]]
    if edit == "delete":
        del found[k]
    elif edit == "add":
        found.insert(k, {"kind": "made-up", "text": text, "witness": None, "quantities": []})
    elif edit in ("text", "kind"):
        found[k][edit] = found[k][edit] + text
    elif edit == "witness":
        found[k]["witness"] = None if found[k]["witness"] else {"q": [[0.0, 0.0]], "x": None}
    elif edit == "quantities":
        found[k]["quantities"] = found[k]["quantities"] + [text]
    else:
        j = (k + 1) % len(found)
        if found[k] == found[j]:
            return
        found[k], found[j] = found[j], found[k]
    items = _verdict([FindingModel.model_validate(f) for f in found])
    assert not all(ok for _, ok, _ in items)
    assert all(n.startswith("findings") for n, ok, _ in items if not ok)
    if edit not in ("swap",):  # a missing or made-up finding is named by its kind
        assert any(n.startswith("findings:") for n, ok, _ in items if not ok)


def test_a_stronger_false_claim_fails_at_its_first_leaf():
    """sup J over F3 of ref-one-robot-empty lies in [437.497, 441.05]; claiming 437.5 (above the
    witness side, below the proved side) cannot re-prove, and the replay stops at one leaf."""
    data = _load("ref-one-robot-empty")
    ws = Workspace.from_dict(data["workspace"])
    prepared, c = prepare(ws), data["workspace"]["certification"]
    region = quantity_region(prepared, "F3(delta, epsilon)", delta=c["delta"],
                             epsilon=c["epsilon"])
    tree = read_tree(data["proof"]["sup_J"])
    J = prepared.model.J
    true_claim = float(data["quantities"]["sup_J"]["upper"])
    assert replay_tree(tree, [J], region, true_claim).ok
    res = replay_tree(tree, [J], region, 437.5)
    assert not res.ok and "does not re-prove" in res.message and "leaf" in res.message


def test_a_broken_bracket_names_its_quantity():
    data = _load("ref-one-robot-empty")
    q = data["quantities"]["sup_J"]
    q["lower"], q["upper"] = q["upper"], q["lower"]
    names = [i.name for i in check_certificate(data).failures]
    assert "sup_J:bracket" in names


def _tamper(data: dict, field: str, k: int) -> bool:
    """Alter one top-level field; True when the field is documented metadata."""
    if field == "verdict":
        data["verdict"] = "holds" if data["verdict"] != "holds" else "fails"
    elif field == "certified":
        data["certified"] = not data["certified"]
    elif field == "workspace":
        data["workspace"]["navigation"]["kappa"] *= 2.0
    elif field == "effective_workspace":
        data["effective_workspace"]["radius"] = data["effective_workspace"]["radius"] - 1.0
    elif field == "quantities":
        name = sorted(data["quantities"])[k % len(data["quantities"])]
        b = data["quantities"][name]
        side = "upper" if b["kind"] == "sup" else "lower"
        other = "lower" if side == "upper" else "upper"
        v = b[side]
        if isinstance(v, str):  # an infinite sound side: a finite claim is stronger
            b[side] = b[other] if not isinstance(b[other], str) else 0.0
        else:
            lo = b[other] if not isinstance(b[other], str) else v - 1.0
            b[side] = (v + lo) / 2 if math.isfinite(lo) and lo != v else lo
            if b[side] == v:
                b["witness"] = {"q": [[1e6, 1e6]], "x": None}
    elif field == "conditions":
        key = ["lemma1", "lemma4", "lemma5", "lemma6", "validity"][k % 5]
        cond = data["conditions"][key]
        cond["verdict"] = "holds" if cond["verdict"] != "holds" else "fails"
    elif field == "findings":
        data["findings"] = data["findings"][1:] if data["findings"] else [
            {"kind": "made-up", "text": "x", "witness": None, "quantities": []}]
    elif field == "proof":
        name = sorted(data["proof"])[k % len(data["proof"])]
        del data["proof"][name]
    elif field == "provenance":
        data["provenance"]["seed"] = 12345
        return True
    return False


@pytest.mark.slow
@settings(max_examples=12, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(field=st.sampled_from(["verdict", "certified", "workspace", "effective_workspace",
                              "quantities", "conditions", "findings", "proof", "provenance"]),
       k=st.integers(0, 20))
def test_every_top_level_alteration_is_rejected_or_documented_metadata(field, k):
    data = copy.deepcopy(_load("ref-one-robot-empty"))
    metadata = _tamper(data, field, k)
    rep = check_certificate(data)
    if metadata:
        assert field in UNCHECKED and rep.ok
    else:
        assert not rep.ok, field
        assert all(i.name for i in rep.failures)


def test_a_validity_verdict_needs_every_emptiness_proof():
    """Deleting one emptiness tree of a 'holds' assumption fails the check by name: the checker
    lists the proofs the verdict needs from the workspace, not from the certificate."""
    data = _load("ref-one-robot-empty")
    names = [n for n in data["proof"] if n.startswith("validity:Fd:")]
    assert names and data["conditions"]["validity"]["entries"]["F_d-B'-disjoint"][
        "verdict"] == "holds"
    del data["proof"][names[0]]
    failed = [i.name for i in check_certificate(data).failures]
    assert "validity:F_d-B'-disjoint:proofs" in failed
