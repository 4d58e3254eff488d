"""run_simulation's files and figures, starts, and argument validation."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from canav_verify.errors import ArgumentError
from canav_verify.report.trajectories import phi_landscape_figure
from canav_verify.scenarios import load_scenario
from canav_verify.simulate import (
    build_system,
    monte_carlo,
    plot_phi_landscape,
    plot_trajectories,
    run_simulation,
    sample_starts,
    start_regions,
)


@pytest.fixture(scope="module")
def three():
    return build_system(load_scenario("ref-three-robots"))


def test_run_simulation_writes_its_files(tmp_path):
    ws = load_scenario("ref-two-robots-one-obstacle")
    res = run_simulation(ws, runs=3, seed=4, out_dir=tmp_path, starts="uniform", t_final=4.0, landscape=phi_landscape_figure)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["phi_landscape.png", "simulation.json", "trajectories.npz",
                     "trajectories.png"]
    data = json.loads((tmp_path / "simulation.json").read_text())
    assert data == json.loads(json.dumps(res.to_dict()))
    assert data["summary"]["runs"] == 3 and len(data["runs"]) == 3
    with np.load(tmp_path / "trajectories.npz") as npz:
        q, x, t = npz["q"], npz["x"], npz["t"]
        assert list(npz["robot_names"]) == ["a", "b"]
    assert q.shape == (3, t.size, 2, 2) and x.shape == (3, t.size, 2)
    assert t[0] == 0.0 and t[-1] == pytest.approx(4.0) and np.all(np.diff(t) > 0)
    # the file's frame: the starts in the npz are the runs' q0
    assert np.allclose(q[:, 0], [r.q0 for r in res.runs])
    for name in ("trajectories.png", "phi_landscape.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_out_dir_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run_simulation(load_scenario("ref-one-robot-empty"), runs=1, t_final=1.0)
    assert list(tmp_path.iterdir()) == []


def test_plots_return_figures(three):
    mc = monte_carlo(three, runs=2, starts="uniform", t_final=2.0)
    assert isinstance(plot_trajectories(mc, three), Figure)
    fig = plot_phi_landscape(three, resolution=41)
    assert isinstance(fig, Figure) and len(fig.axes) >= 3
    with pytest.raises(ArgumentError, match="trajectories"):
        plot_trajectories(monte_carlo(three, runs=1, t_final=1.0, store=False), three)


def test_sampled_starts_lie_in_the_free_space(three):
    rng = np.random.default_rng(0)
    x = three.to_model(three.workspace.target.start)
    eps = three.workspace.certification.epsilon
    q, labels = sample_starts(three, 40, rng=rng, kind="mixed", epsilon=eps)
    beta = three.aux(q, np.broadcast_to(x, (40, 2)))["beta_terms"]
    assert np.all(beta > 0)
    adv = np.array([lab != "uniform" for lab in labels])
    assert adv.sum() == 20
    # every adversarial start lies in a narrow set B'_ij(eps) (eq 21)
    assert np.all(np.min(beta[adv], axis=1) < eps)
    regions = start_regions(three, q, x, delta=0.5, epsilon=eps)
    assert all(r in ("F_0", "F_1", "F_2") for r, a in zip(regions, adv, strict=True) if a)


@pytest.mark.parametrize("kwargs, field", [
    ({"runs": 0}, "runs"),
    ({"integrator": "euler"}, "integrator"),
    ({"starts": "everywhere"}, "starts"),
    ({"starts": np.zeros((2, 5, 2))}, "starts"),
    ({"starts": np.array([[[-10.0, 5.0], [-10.0, 5.5], [-10.0, 15.0]]])}, "q0"),
    ({"t_final": -1.0}, "t_final"),
    ({"estimate": "kalman"}, "estimate"),
    ({"tfinal": 3.0}, "options"),
    ({"seed": -1}, "seed"),
])
def test_bad_arguments_name_the_parameter(three, kwargs, field):
    with pytest.raises(ArgumentError, match=field):
        monte_carlo(three, **kwargs)


def test_results_are_frozen_and_json_clean(three):
    mc = monte_carlo(three, runs=2, starts="adversarial", t_final=1.0, store=False)
    run = mc.runs[0]
    with pytest.raises(AttributeError):
        run.outcome = "x"
    json.dumps(mc.to_dict(), allow_nan=False)
    assert set(run.min_clearance) == {three.pair_label(k) for k in three.pair_keys}


def test_names_with_dollar_signs_do_not_break_the_figures(tmp_path):
    """Names are drawn literally: '$\\bad$' would otherwise be parsed as matplotlib mathtext."""
    from canav_verify.workspace import Workspace

    d = load_scenario("ref-two-robots-one-obstacle").to_dict()
    d["name"] = "$x^$"
    d["robots"][0]["name"], d["robots"][1]["name"] = "$\\bad$", "a$b"
    table = d.get("objective", {}).get("d")
    if isinstance(table, list):
        for entry in table:
            entry["robots"] = ["$\\bad$" if n == "a" else "a$b" for n in entry["robots"]]
    ws = Workspace.from_dict(d)
    run_simulation(ws, runs=1, seed=0, out_dir=tmp_path, t_final=1.0, landscape=phi_landscape_figure)
    assert (tmp_path / "trajectories.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from canav_verify.channel import write_channel_outputs

    d5 = load_scenario("paper-fig5").to_dict()
    d5["robots"][0]["name"] = "$\\bad$"
    paths = write_channel_outputs(Workspace.from_dict(d5), tmp_path / "channel")
    assert all(p.exists() for p in paths.values())
