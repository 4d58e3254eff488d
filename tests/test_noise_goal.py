"""The communication-noise receiver's goal set (inf J > 0) and the lemmas that apply to it."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
import scipy.special
import sympy as sp

from canav_verify.bounds.engine import bound_inf
from canav_verify.certificates.noise_specs import inf_J_spec
from canav_verify.certificates.paper_regions import cond_F_d
from canav_verify.channel.comm_noise import _chord_sympy
from canav_verify.channel.goal_set import (
    APPLIES,
    APPLIES_MODIFIED,
    DOES_NOT_APPLY,
    cond_F3_noise,
    cond_tracking,
    lemma_applicability,
    nonsmooth_features,
)
from canav_verify.errors import ArgumentError
from canav_verify.intervals import Interval, interval_lambdify, truth_lambdify
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic import codegen
from canav_verify.workspace import Workspace

mp.mp.dps = 50


@pytest.fixture
def numpy_erfc(monkeypatch):
    """The witness search's numpy code needs a vectorized erfc (branch "simulate" adds it to
    ``NUMPY_UNITS``; lambdify's default is the scalar ``math.erfc``)."""
    if "erfc" not in codegen.NUMPY_UNITS:
        monkeypatch.setitem(codegen.NUMPY_UNITS, "erfc", scipy.special.erfc)


def _one_robot_noise(**channel) -> Workspace:
    """One robot, no obstacles, a weak link: sigma^2 is large enough to matter."""
    d = load_scenario("paper-fig4").model_dump(mode="python")
    d["robots"] = d["robots"][:1]
    d["obstacles"] = []
    d["channel"].update(transmit_power_dbm=-40.0, noise_floor_dbm=-100.0, **channel)
    d["target"]["region"] = {"center": [70.0, 50.0], "radius": 1.0}
    return Workspace.from_dict(d)


def test_lemma_applicability_of_paper_fig4():
    rows = {r.name: r for r in lemma_applicability(load_scenario("paper-fig4"))}
    assert set(rows) == {"lemma1", "lemma2", "lemma3", "lemma4", "lemma5", "lemma6",
                         "validity", "navigation"}
    assert rows["lemma2"].status == DOES_NOT_APPLY  # inf J > 0: the goal is not J = 0
    assert rows["lemma3"].status == APPLIES and rows["validity"].status == APPLIES
    assert rows["lemma5"].status == DOES_NOT_APPLY  # attenuating obstacles: hess unbounded
    assert rows["lemma1"].status == DOES_NOT_APPLY
    assert rows["navigation"].status == APPLIES_MODIFIED
    assert "tangent rays" in rows["lemma4"].reason
    feat = nonsmooth_features(load_scenario("paper-fig4"))
    assert feat == {"shadow_rays": (0, 1, 2), "near_field_kink": True}


def test_lemma_applicability_depends_on_the_kinks_and_the_receiver():
    rows = {r.name: r for r in lemma_applicability(_one_robot_noise())}
    # no shadow, but the near-field circle (a convex kink of J) is in the workspace
    assert {rows[k].status for k in ("lemma1", "lemma4", "lemma5", "lemma6")} == {DOES_NOT_APPLY}
    assert "near_field_m" in rows["navigation"].reason
    assert rows["navigation"].status == APPLIES_MODIFIED
    assert nonsmooth_features(_one_robot_noise()) == {"shadow_rays": (), "near_field_kink": True}
    assert lemma_applicability(load_scenario("paper-fig3")) == ()


def test_the_chord_grows_like_a_square_root_into_the_shadow():
    # the reason grad J is unbounded on the tangent rays: chord(s) / sqrt(s) -> constant
    b, c, r = (0, 0), (10, 0), 3
    X, Y = sp.symbols("X Y", real=True)
    f = interval_lambdify([X, Y], [_chord_sympy(X, Y, b, c, sp.Integer(r))])
    # the tangent ray from b at angle asin(r/10); step s inward, perpendicular to the ray
    th = math.asin(r / 10)
    ux, uy = math.cos(th), math.sin(th)
    vals = []
    for s in (1e-4, 1e-6, 1e-8):
        p = (20 * ux + s * uy, 20 * uy - s * ux)
        chord = f(Interval.point(p[0]), Interval.point(p[1]))[0]
        vals.append(float(chord.mid()) / math.sqrt(s))
    assert vals[0] > 1.0 and abs(vals[2] / vals[1] - 1) < 1e-3
    # so its slope s^(-1/2) is unbounded: an enclosure of the gradient across the ray is too
    g = sp.diff(_chord_sympy(X, Y, b, c, sp.Integer(r)), Y)
    dg = interval_lambdify([X, Y], [g])(Interval(20 * ux - 1e-3, 20 * ux + 1e-3),
                                         Interval(20 * uy - 1e-3, 20 * uy + 1e-3))[0]
    assert not np.isfinite(dg.hi) or not np.isfinite(dg.lo) or dg.hi - dg.lo > 1e2


def test_inf_J_is_positive_and_its_sound_side_is_below_every_sample(numpy_erfc):
    prepared = prepare(_one_robot_noise())
    spec = inf_J_spec(prepared)
    assert spec.name == "inf_J" and spec.kind == "inf"
    b = bound_inf(spec.expression(), spec.region, max_boxes=3000, budget_s=20.0, gap=1e-3,
                  seed=0, split="absolute")
    assert b.lower > 0.0 and b.lower <= b.upper
    # every feasible sample is >= inf J >= the sound side: a dense grid around the target
    J = interval_lambdify(spec.region.symbols, [spec.expression()])
    c = prepared.to_centred([70.0, 50.0])
    g = np.linspace(-8.0, 8.0, 81)
    qx, qy = np.meshgrid(c[0] + g, c[1] + g)
    vals = J(Interval.point(qx.ravel()), Interval.point(qy.ravel()),
             Interval.point(np.full(qx.size, c[0])), Interval.point(np.full(qx.size, c[1])))[0]
    assert b.lower <= float(vals.lo.min())
    # sigma^2 > 0 everywhere: inf J is bounded away from 0 by the link at the best spot
    assert b.upper >= b.lower and b.lower > 1e-6


def test_tracking_set_with_zero_is_eq22_and_shrinks_the_goal_with_a_positive_level():
    prepared = prepare(load_scenario("paper-fig3"))
    m = prepared.model
    syms = m.symbols
    rng = np.random.default_rng(3)
    pts = rng.uniform(-12, 12, (200, len(syms)))
    pts[:, -2:] = rng.uniform(-1, 1, (200, 2)) + prepared.to_centred([70.0, 50.0])
    ivs = [Interval.point(pts[:, k]) for k in range(len(syms))]
    t0, tfd, t1, f3 = truth_lambdify(syms, [cond_tracking(m, 0.0, 1), cond_F_d(m, 1),
                                            cond_tracking(m, 0.5, 1),
                                            cond_F3_noise(m, 0.5, 1, 4)])(*ivs)
    assert np.array_equal(t0.yes, tfd.yes) and np.array_equal(t0.no, tfd.no)
    assert np.all(t0.yes <= t1.yes)  # a higher level only adds points
    assert np.all(~(f3.yes & t1.yes))  # F3 excludes the tracking set
    with pytest.raises(ArgumentError, match="inf_J_lower"):
        cond_tracking(m, -math.inf, 1)


def test_sup_A_norm2_is_the_squared_gradient_of_sum_f(numpy_erfc):
    from canav_verify.bounds.engine import bound_sup
    from canav_verify.certificates.noise_specs import sup_A_norm2_spec
    from canav_verify.channel.comm_noise import objective_f

    ws = _one_robot_noise()
    prepared = prepare(ws)
    spec = sup_A_norm2_spec(prepared)
    A2 = interval_lambdify(spec.region.symbols, [spec.expression()])
    rng = np.random.default_rng(4)
    c = prepared.center
    best = 0.0
    for _ in range(20):
        q = rng.uniform(-30, 30, 2)
        x = prepared.to_centred([70.0, 50.0]) + rng.uniform(-0.5, 0.5, 2)
        h = 1e-5
        grad = [(objective_f(ws, q + c + h * e, x + c) - objective_f(ws, q + c - h * e, x + c))
                / (2 * h) for e in np.eye(2)]
        ref = float(grad[0] ** 2 + grad[1] ** 2)
        v = A2(*[Interval.point(t) for t in (*q, *x)])[0]
        assert float(v.lo) == pytest.approx(ref, rel=1e-5, abs=1e-9)
        best = max(best, ref)
    b = bound_sup(spec.expression(), spec.region, max_boxes=2000, budget_s=10.0, gap=1e-2,
                  seed=0, split="absolute")
    assert b.upper >= best * (1 - 1e-6) and b.lower <= b.upper


def test_L_bracket_noise_is_eq19_when_A_is_eq17():
    from canav_verify.certificates.formulas import L_bracket
    from canav_verify.channel.goal_set import L_bracket_noise

    N, R, r_s = 2, 50.0, 5.0
    a = 4 * N * (2 * R - r_s) ** 2  # eq 17's sup ||A||^2
    for h in ((2.0, 2.5), (0.3, 0.3), (1e-6, 4.0)):
        ref = L_bracket(h, n_robots=N, R=R, r_s=r_s)
        got = L_bracket_noise(h, (a, a))
        assert got[0] <= ref[1] and ref[0] <= got[1]
        assert got[1] == pytest.approx(ref[1], rel=1e-14) and got[0] == pytest.approx(ref[0],
                                                                                     rel=1e-14)
        assert got[0] <= got[1]
    assert L_bracket_noise((2.0, 2.0), (1.0, math.inf)) == (pytest.approx(1 / (3 * 2**0.5)),
                                                            math.inf)
    assert L_bracket_noise((0.0, 2.0), (1.0, 4.0))[1] == math.inf
