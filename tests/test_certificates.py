"""Certificates end to end on the reference scenarios: known answers, schema, checker, tampering.

Known answers for ``ref-one-robot-empty`` (derived by hand; R = 20, r = 1, r_s = 3, target disc
centre (4, 0) radius 1, delta = 0.5, epsilon = 2, no obstacles, so beta' = (R - r)^2 - ||q||^2):

* sup beta' over F3 = (R - r)^2 = 361, at q = 0 (there J = (||x|| - 3)^2 >= 0.5 for x in the disc
  only when ||x|| <= 3 - sqrt(0.5) or ||x|| >= 3.71: x = (4, 0) gives J = 1);
* sup ||grad beta'|| / beta' = sup 2||q|| / beta' with beta' >= eps, attained where beta' = eps:
  2 sqrt(361 - 2) / 2 = sqrt(359);
* inf ||grad J|| = inf 2 |n - r_s| over J = (n - r_s)^2 >= delta: 2 sqrt(delta) = sqrt(2);
* sup J = (sqrt(359) + 5 - 3)^2 (robot on the far side of the shrunk disc, target at (5, 0)).
"""

from __future__ import annotations

import copy
import json
import math

import jsonschema
import pytest

from canav_verify.certificates.certify import certify
from canav_verify.certificates.schema import certificate_json_schema
from canav_verify.checker import check_certificate
from canav_verify.scenarios import load_scenario


@pytest.fixture(scope="module")
def one_robot():
    return certify(load_scenario("ref-one-robot-empty"), budget_s=60, max_boxes=6000).to_dict()


KNOWN = {
    "sup_beta": 361.0,
    "sup_grad_beta_over_beta": math.sqrt(359.0),
    "inf_grad_J": math.sqrt(2.0),
    "sup_J": (math.sqrt(359.0) + 2.0) ** 2,
}


def _num(v):
    return float(v) if not isinstance(v, str) else float(v.replace("inf", "inf"))


@pytest.mark.parametrize("name", sorted(KNOWN))
def test_known_answers_lie_in_brackets(one_robot, name):
    b = one_robot["quantities"][name]
    lo, hi = _num(b["lower"]), _num(b["upper"])
    v = KNOWN[name]
    assert lo <= v * (1 + 1e-12) and v * (1 - 1e-12) <= hi, (name, lo, v, hi)


def test_sup_beta_is_tight(one_robot):
    b = one_robot["quantities"]["sup_beta"]
    assert _num(b["upper"]) - _num(b["lower"]) < 1e-6


def test_certificate_matches_json_schema(one_robot):
    jsonschema.validate(one_robot, certificate_json_schema())


def test_one_robot_lemma1_is_vacuous(one_robot):
    assert one_robot["conditions"]["lemma1"]["verdict"] == "holds"


def test_kappa_4_fails_lemma4_with_witness(one_robot):
    # kappa = 4 is far below T: the witness side of eq 32's sup exceeds it.
    l4 = one_robot["conditions"]["lemma4"]
    assert l4["verdict"] == "fails"
    assert _num(l4["T_eq32"]["lower"]) > 4
    assert one_robot["quantities"]["sup_ratio_eq32"]["witness"] is not None


def test_checker_accepts_the_certificate(one_robot):
    rep = check_certificate(one_robot)
    assert rep.ok, [(i.name, i.message) for i in rep.failures]


def _tamper(cert, path, value):
    c = copy.deepcopy(cert)
    cur = c
    for p in path[:-1]:
        cur = cur[p]
    cur[path[-1]] = value(cur[path[-1]]) if callable(value) else value
    return c


TAMPER = [
    ("tightened sup_J", ("quantities", "sup_J", "upper"),
     lambda cert: _num(cert["quantities"]["sup_J"]["lower"]) * (1 + 1e-9)),
    ("tightened sup_beta", ("quantities", "sup_beta", "upper"), 360.9999),
    ("tightened inf_grad_J", ("quantities", "inf_grad_J", "lower"), 1.5),
    ("verdict flipped", ("conditions", "lemma4", "verdict"), "holds"),
    ("overall flipped", ("verdict",), "fails"),
    ("L changed", ("conditions", "lemma4", "T_eq36", "upper"), 1.0),
    ("gain changed", ("workspace", "navigation", "kappa"), 1e9),
    ("witness moved", ("quantities", "sup_J", "witness", "q"), [[0.0, 0.0]]),
]


@pytest.mark.parametrize("label,path,value", TAMPER, ids=[t[0] for t in TAMPER])
def test_checker_rejects_tampering(one_robot, label, path, value):
    v = value(one_robot) if callable(value) and path[0] == "quantities" else value
    bad = _tamper(one_robot, path, v)
    rep = check_certificate(bad)
    assert not rep.ok, label


def test_checker_rejects_altered_split_record(one_robot):
    from canav_verify.bounds.proof import ProofTree

    bad = copy.deepcopy(one_robot)
    tree = ProofTree.from_dict(bad["proof"]["sup_J"])
    if tree.n_splits == 0:
        pytest.skip("tree without splits")
    d = tree.to_dict()
    import base64

    import numpy as np

    dims = np.frombuffer(base64.b64decode(d["split_dim"]), dtype=np.uint8).copy()
    dims[0] = (dims[0] + 1) % len(tree.symbols)
    d["split_dim"] = base64.b64encode(dims.tobytes()).decode()
    bad["proof"]["sup_J"] = d
    assert not check_certificate(bad).ok


def test_certificate_json_round_trip(one_robot):
    text = json.dumps(one_robot)
    assert json.loads(text) == one_robot


def _witness_items(data):
    from canav_verify.certificates.schema import CertificateModel
    from canav_verify.checker.check import _Tools
    from canav_verify.pipeline import prepare
    from canav_verify.workspace import Workspace

    prepared = prepare(Workspace.from_dict(data["workspace"]))
    cm = CertificateModel.model_validate(data)
    tools = _Tools(cm, prepared, 64)
    val = cm.conditions.validity
    return [(c.name, c.ok, c.message) for c in
            (tools.witness_in(f"validity:{n}:witness", e.witness_region, e.witness)
             for n, e in val.entries.items() if e.witness is not None)]


def test_validity_witnesses_are_rechecked_and_tampering_caught():
    """Each validity witness is re-checked in arb inside the region it names."""
    from pathlib import Path

    path = Path(__file__).parents[1] / "certificates" / "ref-two-robots-one-obstacle"
    data = json.loads((path / "certificate.json").read_text())
    entries = data["conditions"]["validity"]["entries"]
    with_w = [n for n, e in entries.items() if e.get("witness") is not None]
    assert with_w, "the scenario has failing assumptions with witnesses"
    items = _witness_items(data)
    assert len(items) == len(with_w) and all(ok for _, ok, _ in items), items
    for name in with_w:
        moved = copy.deepcopy(data)
        w = moved["conditions"]["validity"]["entries"][name]["witness"]
        w["q"][0] = [w["q"][0][0] + 40.0, w["q"][0][1]]  # out of every shell
        assert not dict((n, ok) for n, ok, _ in _witness_items(moved))[
            f"validity:{name}:witness"]
        lost = copy.deepcopy(data)
        lost["conditions"]["validity"]["entries"][name]["witness_region"] = "validity:nowhere"
        assert not any(ok for n, ok, _ in _witness_items(lost) if n.endswith(f"{name}:witness"))
