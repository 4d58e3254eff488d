"""The report model: verdict hints from bracket sides, validation, simulations and sweeps."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from test_report_support import base_certificate, variant

from canav_verify.errors import ArgumentError
from canav_verify.report import build_report, sweep_table
from canav_verify.report.advice import verdict_rows
from canav_verify.report.contents import kappa_comparison
from canav_verify.report.simulation import simulation_view


def _conditions(**over):
    cond = {
        "lemma1": {"L": {"lower": 1.0, "upper": 2.0}, "L_active": {"lower": 5.0, "upper": 12.0},
                   "nu": 3.0, "verdict": "fails", "verdict_printed": "fails"},
        "lemma4": {"T_eq32": {"lower": 10.0, "upper": 1.6e4}, "kappa": 5.0, "verdict": "fails"},
        "lemma5": {"eps_s": {"lower": 4.0, "upper": 4.5}, "epsilon": 5.0, "verdict": "fails",
                   "note": ""},
        "lemma6": {"log10_S": {"lower": -3.0, "upper": 1.0},
                   "sigma_max_Phi": {"lower": 0.1, "upper": 0.1}, "log10_mu": 1.0,
                   "verdict": "fails"},
        "validity": {"entries": {"a": {"verdict": "holds"}, "b": {"verdict": "fails"}},
                     "verdict": "fails"},
        "navigation": {"verdict": "holds", "status": "converged", "kappa": 5.0, "delta": 1.0,
                       "leaf_counts": {"saddle": 3, "no_critical_point": 7}, "boxes": 19,
                       "undecided_volume": 0.0, "undecided_fraction": 0.0, "statement": ""},
        "moving_target": {"static": True, "law": "paper", "laws": {}, "verdict": "holds"},
    }
    for k, v in over.items():
        cond[k].update(v)
    return cond


def _complete(cond: dict) -> dict:
    """The schema's remaining fields (formulas, statements) filled in: the hints ignore them."""
    for c in cond.values():
        for v in c.values():
            if isinstance(v, dict) and "lower" in v:
                v.setdefault("formula", "")
                v.setdefault("inputs", [])
    for k, v in {"L": "L_active", "T_eq33": "T_eq32", "T_eq36": "T_eq32"}.items():
        for c in cond.values():
            if v in c and k not in c:
                c[k] = dict(c[v])
    for e in cond["validity"]["entries"].values():
        e.setdefault("statement", "")
        e.setdefault("method", "")
    return cond


def _bracket(d: dict) -> dict:
    return {"kind": "inf", "region": "F3(delta, epsilon)", "witness": None, "method": "",
            "boxes": 0, "seconds": 0.0, "status": "box budget", **d}


def _rows(cond, quantities=None, n=2):
    q = {k: _bracket(v) for k, v in (quantities or {}).items()}
    return {r.key: r for r in verdict_rows(_complete(cond), q, n_robots=n)}


def test_hints_give_the_sound_side_that_would_make_a_failing_condition_hold():
    rows = _rows(_conditions())
    assert "ν > 12 would hold" in rows["lemma1"].hint
    assert "κ > 16000 would hold" in rows["lemma4"].hint
    assert "ε < 4 " in rows["lemma5"].hint
    # sigma < mu S  <=>  log10 mu > log10 sigma - log10 S_lower = -1 - (-3) = 2
    assert "log10 μ > 2 would hold" in rows["lemma6"].hint
    assert "b" in rows["validity"].hint and "a," not in rows["validity"].hint


def test_navigation_and_static_target_rows():
    rows = _rows(_conditions())
    assert rows["navigation"].hint.startswith("certified: 3 saddle, 7 no-critical-point")
    assert "static target" in rows["moving_target"].hint
    rows = _rows(_conditions(navigation={"verdict": "inconclusive", "undecided_fraction": 0.25,
                                         "status": "budget"}))
    assert "0.25" in rows["navigation"].hint and "navigation_max_boxes" in rows["navigation"].hint


def test_hints_for_infinite_sound_sides_say_that_no_gain_can_be_certified():
    cond = _conditions(lemma4={"T_eq32": {"lower": 196.0, "upper": "inf"}},
                       lemma6={"log10_S": {"lower": "-inf", "upper": "-inf"}})
    rows = _rows(cond, {"inf_grad_J": {"lower": 0.0, "upper": 1e-6}})
    assert "no κ can be certified" in rows["lemma4"].hint
    assert "inf ‖∇_q J‖ over F3 is 0" in rows["lemma4"].hint
    assert "no μ can be certified" in rows["lemma6"].hint


def test_hints_for_inconclusive_and_holding_conditions():
    cond = _conditions(lemma4={"T_eq32": {"lower": 3.0, "upper": 50.0}, "kappa": 10.0,
                               "verdict": "inconclusive"},
                       lemma1={"nu": 20.0, "verdict": "holds"})
    rows = _rows(cond)
    assert "gap [3, 50]" in rows["lemma4"].hint and "κ > 50" in rows["lemma4"].hint
    assert rows["lemma4"].hint.startswith("inconclusive")
    assert rows["lemma1"].hint.startswith("holds")
    assert _rows(cond, n=1)["lemma1"].hint.startswith("vacuous")


def test_report_of_a_real_certificate():
    cert = base_certificate()
    r = build_report(cert)
    assert r.verdict == cert["verdict"] and r.certified == cert["certified"]
    assert [v.key for v in r.verdict_rows] == ["lemma1", "lemma4", "lemma5", "lemma6",
                                                "validity", "navigation", "moving_target"]
    for v in r.verdict_rows:
        assert v.verdict == (cert["conditions"][v.key]["verdict"])
    assert [q.name for q in r.quantities] == list(cert["quantities"])
    for q in r.quantities:
        b = cert["quantities"][q.name]
        assert q.sound_side == ("upper" if b["kind"] == "sup" else "lower")
    assert r.provenance.command == "canav check FOLDER/certificate.json"
    assert [f.kind for f in r.findings] == [f["kind"] for f in cert["findings"]]
    assert not r.scene.model_obstacles
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.verdict = "holds"


def test_malformed_certificates_are_rejected_naming_the_field(tmp_path):
    cert = base_certificate()
    del cert["conditions"]["lemma4"]
    with pytest.raises(ArgumentError, match=r"certificate\.conditions\.lemma4"):
        build_report(cert)
    cert = base_certificate()
    cert["verdict"] = "maybe"
    with pytest.raises(ArgumentError, match=r"certificate\.verdict"):
        build_report(cert)
    cert = base_certificate()
    cert["workspace"]["robots"][0]["radius"] = -1.0
    with pytest.raises(ArgumentError, match=r"certificate\.workspace: robots\[0\]\.radius"):
        build_report(cert)
    with pytest.raises(ArgumentError, match="certificate: cannot read"):
        build_report(tmp_path / "missing.json")
    with pytest.raises(ArgumentError, match="certificate: expected"):
        build_report(42)


def _mc_dict(n_runs=3, T=7, N=2):
    t = np.linspace(0, 1, T)
    q = np.zeros((n_runs, T, N, 2))
    q[..., 0] = t[None, :, None] * 3 - 10
    x = np.zeros((n_runs, T, 2)) + [4.0, 0.0]
    runs = [{"index": k, "outcome": "completed", "reached_Fd": k > 0, "time_to_Fd": 0.5,
             "final_J": 0.1, "stuck": False, "stuck_kind": None,
             "min_clearance": {"r1-r2": 2.0}, "collision_pair": None} for k in range(n_runs)]
    summary = {"runs": n_runs, "collisions": 0, "stuck": 0, "reached_Fd": n_runs - 1,
               "time_to_Fd_median": 0.5}
    return {"settings": {"workspace": "w", "seed": 0, "kappa": 4.0,
                         "options": {"t_final": 1.0, "dt": 0.1, "law": {"label": "paper"}}},
            "summary": summary, "runs": runs, "trajectories": {"t": t, "q": q, "x": x}}


def test_simulation_view_merges_a_monte_carlo_dict_and_a_cross_check():
    cc = {"gains": {"kappa": 4.0}, "claims": {"collision-free": "not certified"},
          "consistent": True, "contradictions": [], "start_regions": {"F_3": 3},
          "kappa_threshold": {"kappa_found": 2.0, "kappa_clear": 3.0, "certified_T": None,
                              "conservatism": None, "note": ""}}
    s = simulation_view([_mc_dict(), cc])
    assert s.kappa == 4.0 and s.n_runs == 3 and s.count("reached_Fd") == 2
    assert s.trajectories.q.shape == (3, 7, 2, 2) and not s.trajectories.q.flags.writeable
    assert s.cross_check.threshold["kappa_clear"] == 3.0
    r = build_report(variant(2, 1), simulation=[_mc_dict(), cc])
    rows = {k: v for k, v, _ in kappa_comparison(r)}
    assert rows["κ of the simulated law"] == "4"
    assert rows["empirical threshold (smallest κ with none found)"] == "3"
    assert rows["outcome at that κ"].startswith("2/3 reached F_d")
    with pytest.raises(ArgumentError, match="simulation"):
        simulation_view({"runs": []})
    bad = _mc_dict()
    bad["trajectories"]["q"] = np.zeros((3, 7, 2))
    with pytest.raises(ArgumentError, match="simulation.trajectories"):
        simulation_view(bad)


def test_sweep_rows_from_certificates_and_mappings():
    cert = base_certificate()
    rows = [cert, {"delta": 0.25, "epsilon": 2.0, "kappa": 8.0, "T": [1.5, "inf"],
                   "log10_S": {"lower": "-inf", "upper": -3.0}, "verdict": "fails"}]
    t = sweep_table(rows)
    assert t.rows[0].delta == cert["workspace"]["certification"]["delta"]
    assert t.rows[1].T == (1.5, math.inf) and t.rows[1].log10_S == (-math.inf, -3.0)
    assert t.varied == ("delta", "kappa")
    with pytest.raises(ArgumentError, match=r"sweep\[0\]: unknown key 'delt'"):
        sweep_table([{"delt": 1.0}])
    with pytest.raises(ArgumentError, match=r"sweep\[0\]\.T"):
        sweep_table([{"T": [2.0, 1.0]}])
    with pytest.raises(ArgumentError, match=r"sweep\[0\]\.T: expected a bracket"):
        sweep_table([{"T": ["1.5", "inf"]}])
    with pytest.raises(ArgumentError, match="non-empty"):
        sweep_table([])


def test_load_simulation_reads_the_folder_of_canav_simulate(tmp_path):
    import json

    from canav_verify.report import load_simulation

    d = _mc_dict()
    tr = d.pop("trajectories")
    (tmp_path / "simulation.json").write_text(json.dumps(d), encoding="utf-8")
    np.savez_compressed(tmp_path / "trajectories.npz", **tr, robot_names=np.array(["a", "b"]))
    s = simulation_view(load_simulation(tmp_path))
    assert s.trajectories.q.shape == tr["q"].shape and s.n_runs == 3
    with pytest.raises(ArgumentError, match="folder: cannot read"):
        load_simulation(tmp_path / "nowhere")
