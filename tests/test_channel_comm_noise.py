"""Communication-noise receiver (eqs 50-51): sigma^2(SNR), f, and the SymPy builders."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from canav_verify.channel import compute_snr_map
from canav_verify.channel.comm_noise import (
    bit_error_probability,
    noise_variance,
    objective_f,
    quantizer_step,
    sigma2_at,
    sigma2_for_spec,
    sigma2_sympy,
    snr_sympy,
)
from canav_verify.channel.snr_model import DeterministicChannel
from canav_verify.errors import ArgumentError
from canav_verify.scenarios import load_scenario
from canav_verify.workspace import Workspace


def test_bit_error_probability_known_values():
    # BPSK: P_b = Q(sqrt(2 Eb/N0)); Q(sqrt(2)) = 0.0786496 at 0 dB, 3.8721e-6 at 10 dB.
    assert bit_error_probability(0.0) == pytest.approx(0.0786496035, rel=1e-8)
    assert bit_error_probability(10.0) == pytest.approx(3.872108215e-6, rel=1e-8)
    assert bit_error_probability(-200.0) == pytest.approx(0.5, abs=1e-9)
    p = bit_error_probability(np.linspace(-20, 30, 101))
    assert np.all(np.diff(p) <= 0) and np.all((p >= 0) & (p <= 0.5))


def test_noise_variance_limits():
    rng, b = 100.0, 8
    delta = quantizer_step(rng, b)
    assert delta == pytest.approx(100 / 256)
    assert noise_variance(60.0, range_m=rng, bits=b) == pytest.approx(delta**2 / 12, rel=1e-12)
    # no information (P_b = 1/2): Delta^2/12 + (range^2 - Delta^2)/6, about range^2 / 6
    assert noise_variance(-300.0, range_m=rng, bits=b) == pytest.approx(
        delta**2 / 12 + (rng**2 - delta**2) / 6, rel=1e-9)
    assert noise_variance(60.0, range_m=rng, bits=b, shifted=True) == 0.0
    s = noise_variance(np.linspace(-10, 30, 81), range_m=rng, bits=b)
    assert np.all(np.diff(s) <= 0)
    with pytest.raises(ArgumentError, match="bits"):
        noise_variance(0.0, range_m=rng, bits=0)
    with pytest.raises(ArgumentError, match="range_m"):
        noise_variance(0.0, range_m=-1.0)


def test_noise_variance_matches_a_monte_carlo_quantizer_over_a_binary_symmetric_channel():
    # Independently simulate: uniform coordinate on [0, range), b-bit quantizer (reconstruction
    # at cell centres), natural binary code, independent bit flips with probability P_b.
    rng_m, bits, snr_db = 40.0, 5, 2.0
    pb = float(bit_error_probability(snr_db))
    gen = np.random.default_rng(11)
    n = 400_000
    s = gen.uniform(0, rng_m, n)
    delta = rng_m / 2**bits
    k = np.minimum((s / delta).astype(np.int64), 2**bits - 1)
    flips = gen.uniform(size=(n, bits)) < pb
    mask = (flips * (1 << np.arange(bits))).sum(axis=1)
    received = ((k ^ mask) + 0.5) * delta
    err = received - s
    expect = noise_variance(snr_db, range_m=rng_m, bits=bits)
    assert abs(err.mean()) < 0.05
    assert err.var() == pytest.approx(expect, rel=0.02)


def test_snr_sympy_matches_the_numpy_model():
    ws = load_scenario("paper-fig4")
    qx, qy = sp.symbols("qx qy", real=True)
    expr = snr_sympy(ws, qx, qy)  # centred frame
    f = sp.lambdify((qx, qy), expr, "mpmath")
    det = DeterministicChannel.from_workspace(ws)
    rng = np.random.default_rng(2)
    pts = rng.uniform(-50, 50, (150, 2))
    pts[:3] = [(-35.0, 0.0), (-34.5, 0.2), (-3.0, 22.0)]  # base station, near field, in an obstacle
    got = np.array([float(f(float(x), float(y))) for x, y in pts])
    want = det.snr_db(pts[:, 0] + 50.0, pts[:, 1] + 50.0)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    plain = snr_sympy(ws, qx, qy, include_shadowing=False, margin_db=3.0)
    assert not plain.has(sp.Piecewise)
    assert float(plain.subs({qx: 0, qy: 0})) == pytest.approx(
        float(expr.subs({qx: 0, qy: 0})) - 3.0, abs=1e-9)  # (0, 0) is in line of sight


def _worst_point(ws):
    """The node of the workspace (centred frame) with the lowest deterministic SNR."""
    m = compute_snr_map(ws)
    X, Y = np.meshgrid(m.x, m.y)
    inside = np.hypot(X - 50.0, Y - 50.0) < 48.0
    k = np.argmin(np.where(inside, m.deterministic, np.inf))
    return float(X.flat[k] - 50.0), float(Y.flat[k] - 50.0)


def _noisy_fig4():
    """paper-fig4 with 15 dB less power, so that the communication noise matters somewhere."""
    d = load_scenario("paper-fig4").to_dict()
    d["channel"]["transmit_power_dbm"] -= 15.0
    return Workspace.from_dict(d)


def test_sigma2_sympy_and_numpy_agree_and_plug_into_a_model_spec():
    ws = _noisy_fig4()
    worst = _worst_point(ws)
    qx, qy = sp.symbols("qx qy", real=True)
    s2 = sigma2_for_spec(ws, bits=6)(qx, qy)
    assert s2 == sigma2_sympy(ws, qx, qy, bits=6)
    full = sigma2_sympy(ws, qx, qy, bits=6, shifted=False)
    f, g = (sp.lambdify((qx, qy), e, "mpmath") for e in (s2, full))
    floor = (100 / 2**6) ** 2 / 12
    for x, y in [(20.0, 0.0), (45.0, 20.0), (10.0, 35.0), (-30.0, 1.0), worst]:
        ref = float(sigma2_at(ws, x + 50.0, y + 50.0, bits=6))
        assert float(f(x, y)) == pytest.approx(ref, rel=1e-9, abs=1e-300)
        assert float(g(x, y)) == pytest.approx(ref + floor, rel=1e-12)
    assert float(f(*worst)) > 0.1  # a point where the communication noise matters (m^2)


def test_objective_f_is_non_negative_and_minimal_on_the_sweet_spot_ring_in_good_coverage():
    ws = load_scenario("paper-fig4")
    m = compute_snr_map(ws)
    x = np.array([30.0, 50.0])  # near the base station: SNR is high, sigma^2 ~ its floor
    t = np.linspace(0, 2 * np.pi, 90)
    radii = np.linspace(0.0, 10.0, 101)
    q = x + radii[:, None, None] * np.stack([np.cos(t), np.sin(t)], -1)[None]
    f = objective_f(ws, q, x, snr_map=m)
    assert np.all(f >= 0)
    best = radii[np.argmin(f.mean(axis=1))]
    assert best == pytest.approx(ws.sensing.r_s, abs=0.11)
    # where the SNR is lowest the communication term is largest
    ws = _noisy_fig4()
    m = compute_snr_map(ws)
    wx, wy = _worst_point(ws)
    worst = np.array([wx + 50.0, wy + 50.0])
    s_worst = float(sigma2_at(ws, *worst, snr_map=m))
    assert s_worst == max(float(sigma2_at(ws, 50.0 + a, 50.0 + b, snr_map=m))
                          for a, b in [(0, 0), (10, 10), (-20, 5), (wx, wy)])
    assert float(objective_f(ws, worst, worst + [ws.sensing.r_s, 0.0], snr_map=m)) \
        == pytest.approx(s_worst, rel=1e-12, abs=1e-300)
    assert math.isfinite(float(objective_f(ws, worst, worst, snr_map=m)))
