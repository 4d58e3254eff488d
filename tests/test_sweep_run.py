"""run_sweep end to end: both executors agree, resume skips finished points, failures are
recorded without stopping the sweep, bad arguments are rejected before any work.

Tiny box budgets with a generous time budget (budget_s=300, max_boxes=300) on
ref-one-robot-empty: a point takes a few seconds, and only the box budget binds, so the rows are
the same on every run and on both executors (a binding time budget would make them depend on
the machine's load).
"""

import csv
import importlib.util
import io
import json

import pytest

from canav_verify.errors import ArgumentError
from canav_verify.scenarios import load_scenario
from canav_verify.sweep import run_sweep

BUDGET = {"budget_s": 300, "max_boxes": 300}
PARAMS = ["delta=0.5:1.5:2"]  # two points: each certifies (~10 s of CPU)
HAS_DASK = importlib.util.find_spec("distributed") is not None


def _comparable(result):
    """The rows without wall-clock seconds."""
    return [{k: v for k, v in row.items() if k not in ("seconds", "cpu_seconds")}
            for row in result.rows()]


@pytest.fixture(scope="module")
def ws():
    return load_scenario("ref-one-robot-empty")


@pytest.fixture(scope="module")
def local_run(ws, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep_local")
    calls = []
    res = run_sweep(ws, PARAMS, executor="local", workers=2, out_dir=out,
                    progress=lambda d, t: calls.append((d, t)), **BUDGET)
    return res, out, calls


def test_local_sweep_rows_files_and_progress(local_run):
    res, out, calls = local_run
    assert res.n_points == 2 and res.computed == 2 and res.skipped == 0 and res.n_failed == 0
    assert calls[0] == (0, 2) and calls[-1] == (2, 2) and len(calls) == 3
    assert sorted(p.name for p in (out / "points").iterdir()) == sorted(
        f"{r['key']}.json" for r in res.records)
    rows = list(csv.DictReader(io.StringIO((out / "results.csv").read_text())))
    assert [float(r["delta"]) for r in rows] == [0.5, 1.5]
    for r in rows:
        assert r["status"] == "ok" and r["verdict"] in ("holds", "fails", "inconclusive")
        assert float(r["T_lower"]) <= float(r["T_upper"])
        assert float(r["log10_S_lower"]) <= float(r["log10_S_upper"])
    # the point's gains are the swept values; the rest is the workspace's
    assert [r["gains"]["delta"] for r in res.records] == [0.5, 1.5]
    assert {r["gains"]["kappa"] for r in res.records} == {4.0}
    assert (out / "T_sweep.png").stat().st_size > 0 and not (out / "verdict_map.png").exists()


@pytest.mark.slow  # ~60 s: a dask cluster's workers import and compile everything afresh
@pytest.mark.skipif(not HAS_DASK, reason="dask/distributed not installed "
                    "(pip install 'canav-verify[dask]')")
def test_dask_gives_identical_results(ws, local_run, tmp_path):
    res, _, _ = local_run
    dres = run_sweep(ws, PARAMS, executor="dask", workers=2, out_dir=tmp_path, **BUDGET)
    assert dres.n_points == 2 and dres.computed == 2
    assert _comparable(dres) == _comparable(res)


def test_resume_skips_finished_points(ws, local_run):
    res, out, _ = local_run
    again = run_sweep(ws, PARAMS, executor="local", workers=2, out_dir=out, **BUDGET)
    assert again.computed == 0 and again.skipped == 2
    assert _comparable(again) == _comparable(res)
    # an interrupted sweep: one point missing on disk is the only one recomputed
    gone = out / "points" / f"{res.records[1]['key']}.json"
    kept = out / "points" / f"{res.records[0]['key']}.json"
    mtime = kept.stat().st_mtime_ns
    gone.unlink()
    calls = []
    third = run_sweep(ws, PARAMS, executor="local", workers=2, out_dir=out,
                      progress=lambda d, t: calls.append((d, t)), **BUDGET)
    assert third.computed == 1 and third.skipped == 1 and calls[0] == (1, 2)
    assert gone.exists() and kept.stat().st_mtime_ns == mtime
    assert _comparable(third) == _comparable(res)


def test_failing_points_are_recorded_and_the_sweep_continues(tmp_path):
    d = load_scenario("ref-one-robot-empty").to_dict()
    # valid, but no effective workspace remains: certify fails at the channel step
    d["channel"] = {"enabled": True, "receiver": "packet-dropping", "threshold_db": 900.0}
    from canav_verify.workspace import Workspace

    noisy = Workspace.from_dict(d)
    res = run_sweep(noisy, ["kappa=2:4:3"], workers=1, out_dir=tmp_path, **BUDGET)
    assert res.n_points == 3 and res.computed == 3 and res.n_failed == 3
    for rec in res.records:
        assert rec["status"] == "failed" and rec["error"]["stage"] == "certify"
        assert rec["error"]["type"] == "InfeasibleWorkspaceError"
        assert "infeasible effective workspace" in rec["error"]["message"]
        on_disk = json.loads((tmp_path / "points" / f"{rec['key']}.json").read_text())
        assert on_disk["error"] == rec["error"]
    rows = list(csv.DictReader(io.StringIO((tmp_path / "results.csv").read_text())))
    assert len(rows) == 3 and {r["error_type"] for r in rows} == {"InfeasibleWorkspaceError"}
    # a recorded failure is a result: skipped on resume, recomputed with retry_failed
    assert run_sweep(noisy, ["kappa=2:4:3"], workers=1, out_dir=tmp_path,
                     **BUDGET).computed == 0
    assert run_sweep(noisy, ["kappa=2:4:3"], workers=1, out_dir=tmp_path, retry_failed=True,
                     **BUDGET).computed == 3


@pytest.mark.parametrize("kwargs, needle", [
    ({"params": ["delt=0:1:3"]}, "'delt'"),
    ({"params": ["kappa=1:2:3"], "what": "prove"}, "what"),
    ({"params": ["kappa=1:2:3"], "executor": "ray"}, "executor"),
    ({"params": ["kappa=1:2:3"], "workers": 0}, "workers"),
    ({"params": ["kappa=1:2:3"], "budget_s": -1.0}, "budget_s"),
    ({"params": ["kappa=1:2:3"], "max_boxes": 1.5}, "max_boxes"),
    ({"params": ["kappa=1:2:3"], "what": "simulate", "runs": 0}, "runs"),
])
def test_bad_arguments_raise_before_any_work(ws, tmp_path, kwargs, needle):
    params = kwargs.pop("params")
    with pytest.raises(ArgumentError, match=needle):
        run_sweep(ws, params, out_dir=tmp_path / "out", **kwargs)
    assert not (tmp_path / "out").exists()
