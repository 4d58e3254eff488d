"""Target dynamics, fused estimate and control laws of the simulator (known answers)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from canav_verify.errors import ArgumentError
from canav_verify.simulate.control import LOG_MAX_SPEED, ControlLaw, velocity
from canav_verify.simulate.estimate import fuse, measurement_std
from canav_verify.simulate.target import discretize, psd_factor, sample_target_paths


def test_psd_factor_of_singular_covariance():
    Q = np.array([[4.0, 2.0], [2.0, 1.0]])  # rank 1: (2, 1)(2, 1)^T
    L = psd_factor(Q)
    assert np.allclose(L @ L.T, Q, atol=1e-12)
    # the null direction (1, -2) gets no noise at all
    assert np.allclose(np.array([1.0, -2.0]) @ L, 0.0, atol=1e-12)
    assert np.array_equal(psd_factor(np.zeros((2, 2))), np.zeros((2, 2)))


def test_psd_factor_rejects_indefinite_and_asymmetric():
    with pytest.raises(ArgumentError, match="cov"):
        psd_factor([[1.0, 0.0], [0.0, -1.0]])
    with pytest.raises(ArgumentError, match="symmetric"):
        psd_factor([[1.0, 0.5], [0.0, 1.0]])


def test_discretize_known_answers():
    # Phi = 0: A = I and the noise covariance over h is Q h (Brownian motion).
    Q = np.array([[0.3, 0.1], [0.1, 0.2]])
    A, cov = discretize(np.zeros((2, 2)), Q, 0.5)
    assert np.allclose(A, np.eye(2), atol=1e-14)
    assert np.allclose(cov, 0.5 * Q, atol=1e-14)
    # a rotation at rate w: A is the rotation by w h; with Q = q I the covariance is q h I
    # (the rotation preserves an isotropic covariance).
    w, h = 0.3, 0.7
    A, cov = discretize([[0.0, -w], [w, 0.0]], 0.2 * np.eye(2), h)
    c, s = math.cos(w * h), math.sin(w * h)
    assert np.allclose(A, [[c, -s], [s, c]], atol=1e-13)
    assert np.allclose(cov, 0.2 * h * np.eye(2), atol=1e-13)
    # a stable scalar OU process per axis: var = q (1 - e^{-2 a h}) / (2 a)
    a = 0.8
    _, cov = discretize(-a * np.eye(2), np.eye(2), h)
    assert cov[0, 0] == pytest.approx((1 - math.exp(-2 * a * h)) / (2 * a), rel=1e-12)


def test_target_paths_statistics_and_seeds():
    Q = np.array([[0.04, 0.0], [0.0, 0.0]])  # singular: no noise in y
    rngs = [np.random.default_rng(k) for k in range(400)]
    p = sample_target_paths(np.zeros((2, 2)), Q, [1.0, 2.0], t_final=10.0, h=0.1, rngs=rngs)
    assert p.nodes.shape == (400, 101, 2)
    assert np.all(p.nodes[:, :, 1] == 2.0)  # the null direction of Q stays exactly fixed
    inc = np.diff(p.nodes[:, :, 0], axis=1).ravel()
    assert inc.var() == pytest.approx(0.04 * 0.1, rel=0.05)  # 40000 increments
    again = sample_target_paths(np.zeros((2, 2)), Q, [1.0, 2.0], t_final=10.0, h=0.1,
                                rngs=[np.random.default_rng(k) for k in range(3)])
    assert np.array_equal(again.nodes, p.nodes[:3])  # run k depends on its generator only
    # linear interpolation between nodes
    assert np.allclose(p.at(0.05), 0.5 * (p.nodes[:, 0] + p.nodes[:, 1]))


def test_noise_free_target_follows_the_exponential():
    w = 0.02
    p = sample_target_paths([[0.0, -w], [w, 0.0]], np.zeros((2, 2)), [10.0, 0.0],
                            t_final=50.0, h=0.05, rngs=[np.random.default_rng(0)])
    t = 50.0
    assert np.allclose(p.nodes[0, -1], [10 * math.cos(w * t), 10 * math.sin(w * t)], atol=1e-9)


def test_fusion_weights_are_inverse_variances():
    # two robots with sigma_1 = 1 and sigma_2 = 2 (alpha = 1, r_s = 0, distances 1 and 2):
    # weights 1/1 : 1/4, i.e. x_hat = (4 z_1 + z_2) / 5
    q = np.array([[1.0, 0.0, 0.0, 2.0]])
    x = np.array([[0.0, 0.0]])
    e = np.array([[[1.0, -1.0], [0.5, 2.0]]])
    sig = measurement_std(q, x, alpha=1.0, r_s=0.0)
    assert np.allclose(sig, [[1.0, 2.0]])
    z1, z2 = x[0] + 1.0 * e[0, 0], x[0] + 2.0 * e[0, 1]
    assert np.allclose(fuse(q, x, e, alpha=1.0, r_s=0.0)[0], (4 * z1 + z2) / 5)


def test_fusion_guards_zero_and_tiny_variances():
    x = np.array([[3.0, 4.0]])
    e = np.array([[[5.0, 5.0], [-7.0, 2.0]]])
    # robot 0 exactly on the sweet-spot circle: R_0 = 0, its measurement is exact
    q = np.array([[3.0 + 5.0, 4.0, 3.0 + 9.0, 4.0]])
    assert np.array_equal(fuse(q, x, e, alpha=0.01, r_s=5.0), x)
    # robot 0 at 1e-200 from it: weights 1e400 apart, no overflow, the estimate is z_0
    q = np.array([[3.0 + 5.0 + 1e-200, 4.0, 3.0 + 9.0, 4.0]])
    with np.errstate(all="raise"):
        out = fuse(q, x, e, alpha=0.01, r_s=5.0)
    assert np.allclose(out, x, atol=1e-150)


def test_paper_speed_in_log_space():
    d = np.array([[0.6, 0.8]])
    # mu = 1e300, ||grad phi|| = 1e-300: speed 1 (neither factor is representable as a product
    # of doubles that keeps both, but their logs are)
    u, ls, under, over = velocity(ControlLaw("paper", log10_mu=300.0),
                                  np.array([-300.0 * math.log(10)]), d)
    assert np.allclose(u, [[-0.6, -0.8]], rtol=1e-12)
    assert not under[0] and not over[0]
    # far below the smallest double: flagged as an underflow, not silently 0
    u, ls, under, over = velocity(ControlLaw("paper", log10_mu=0.0), np.array([-1e5]), d)
    assert under[0] and ls[0] == -1e5
    # far above the largest double: clipped and flagged
    with np.errstate(over="raise"):
        u, ls, under, over = velocity(ControlLaw("paper", log10_mu=400.0), np.array([0.0]), d)
    assert over[0] and np.all(np.isfinite(u))
    assert math.log(np.hypot(*u[0])) == pytest.approx(LOG_MAX_SPEED)
    # an exact zero gradient is not an underflow
    _, _, under, _ = velocity(ControlLaw("paper"), np.array([-np.inf]), np.zeros((1, 2)))
    assert not under[0]


def test_other_laws_are_labelled_and_bounded():
    d = np.array([[1.0, 0.0], [0.0, 1.0], [0.6, -0.8]])
    lg = np.log(np.array([1e-30, 1.0, 10.0]))
    norm = ControlLaw("normalized", v_max=2.0)
    assert "NOT the paper's law" in norm.label and not norm.is_paper
    u, *_ = velocity(norm, lg, d)
    assert np.allclose(np.linalg.norm(u, axis=1), 2.0)
    sched = ControlLaw("scheduled", log10_mu=1.0)
    assert "not the certified law" in sched.label and not sched.is_paper
    # mu_eff = mu (1 + e^-t): the paper's gain where t >> 0 (J^kappa << beta'), and a gain
    # that cancels the saturation where t << 0 (1e-30 * e^{69.08} = 1)
    t = np.array([40.0, 0.0, -math.log(1e30)])
    u, *_ = velocity(sched, lg, d, t)
    expect = 10.0 * (1.0 + np.exp(-t)) * np.exp(lg)
    assert np.allclose(np.linalg.norm(u, axis=1), expect, rtol=1e-12)
    assert np.allclose(np.linalg.norm(u, axis=1)[0], 10.0 * 1e-30)
    capped = ControlLaw("scheduled", log10_mu=1.0, v_max=3.0)
    u, *_ = velocity(capped, lg, d, t)
    assert np.allclose(np.linalg.norm(u, axis=1), np.minimum(expect, 3.0), rtol=1e-12)
    with pytest.raises(ArgumentError, match="t"):
        velocity(sched, lg, d)


def test_control_law_validation_names_the_field():
    with pytest.raises(ArgumentError, match="law.v_max"):
        ControlLaw("normalized")
    with pytest.raises(ArgumentError, match="law.kind"):
        ControlLaw("fast")
    with pytest.raises(ArgumentError, match="law.v_max"):
        ControlLaw("scheduled", v_max=-1.0)
