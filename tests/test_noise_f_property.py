"""eq 51's f and the chord term: enclosures contain 50-digit values; margin_db and bits."""

from __future__ import annotations

import subprocess
import sys

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from canav_verify.channel.comm_noise import (
    _chord_sympy,
    noise_variance,
    sigma2_at,
    sigma2_sympy,
    snr_sympy,
)
from canav_verify.channel.snr_model import DeterministicChannel
from canav_verify.errors import WorkspaceError
from canav_verify.intervals import Interval, interval_lambdify
from canav_verify.scenarios import load_scenario, scenario_text
from canav_verify.workspace import Workspace, loads_workspace

mp.mp.dps = 50
X, Y, XX, XY = sp.symbols("X Y XX XY", real=True)


def _chord_mp(q, b, c, r):
    """Length of the segment b -> q inside the disc (c, r), solved in the segment's parameter t:
    |b + t (q - b) - c|^2 = r^2, t clipped to [0, 1] (independent of the closed form)."""
    vx, vy = q[0] - b[0], q[1] - b[1]
    wx, wy = c[0] - b[0], c[1] - b[1]
    A = vx * vx + vy * vy
    if A == 0:
        return mp.mpf(0)
    B = wx * vx + wy * vy
    C = wx * wx + wy * wy - r * r
    disc = B * B - A * C
    if disc <= 0:
        return mp.mpf(0)
    t1, t2 = (B - mp.sqrt(disc)) / A, (B + mp.sqrt(disc)) / A
    return max(mp.mpf(0), min(t2, mp.mpf(1)) - max(t1, mp.mpf(0))) * mp.sqrt(A)


def _f_mp(ws: Workspace, q, x):
    """eq 51's f at 50 digits from the workspace's numbers (file frame)."""
    ch, pl = ws.channel, ws.channel.path_loss
    b = [mp.mpf(repr(v)) for v in ws.base_station.position]
    d = mp.sqrt((q[0] - b[0]) ** 2 + (q[1] - b[1]) ** 2)
    snr = (mp.mpf(repr(ch.transmit_power_dbm)) + mp.mpf(repr(pl.K_db))
           - mp.mpf(repr(ch.noise_floor_dbm)) - mp.mpf(repr(ch.margin_db))
           - 10 * mp.mpf(repr(pl.exponent)) * mp.log10(max(d, mp.mpf(repr(pl.near_field_m)))))
    for o in ws.obstacles:
        c = [mp.mpf(repr(v)) for v in o.center]
        snr -= mp.mpf(repr(o.attenuation_db_per_m)) * _chord_mp(q, b, c, mp.mpf(repr(o.radius)))
    R = mp.mpf(repr(ws.workspace.radius))
    delta = 2 * R / mp.mpf(2) ** ws.channel.bits
    pb = mp.erfc(mp.sqrt(mp.power(10, snr / 10))) / 2
    a, r_s = mp.mpf(repr(ws.sensing.alpha)), mp.mpf(repr(ws.sensing.r_s))
    dist = mp.sqrt((q[0] - x[0]) ** 2 + (q[1] - x[1]) ** 2)
    return a * (dist - r_s) ** 2 + pb * (4 * R * R - delta * delta) / 3


def _ws(**channel) -> Workspace:
    d = load_scenario("paper-fig4").model_dump(mode="python")
    pl = channel.pop("path_loss", {})
    atten = channel.pop("attenuation", None)
    d["channel"].update(channel)
    d["channel"]["path_loss"].update(pl)
    if atten is not None:
        for o in d["obstacles"]:
            o["attenuation_db_per_m"] = atten
    return Workspace.from_dict(d)


def _f_expr(ws):
    a = sp.Rational(repr(ws.sensing.alpha))
    r_s = sp.Rational(repr(ws.sensing.r_s))
    return a * (sp.sqrt((X - XX) ** 2 + (Y - XY) ** 2) - r_s) ** 2 + sigma2_sympy(
        ws, X, Y, centred=False)


_CHANNELS = dict(power=st.floats(-40.0, 20.0), floor=st.floats(-130.0, -80.0),
                 k=st.floats(-60.0, -30.0), exponent=st.floats(2.0, 4.5),
                 margin=st.floats(0.0, 15.0), atten=st.floats(0.0, 3.0),
                 bits=st.integers(1, 32), seed=st.integers(0, 2**31))


@settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**_CHANNELS)
def test_enclosure_of_f_contains_f_at_50_digits(power, floor, k, exponent, margin, atten, bits,
                                                 seed):
    _f_property(power, floor, k, exponent, margin, atten, bits, seed)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**_CHANNELS)
def test_enclosure_of_f_contains_f_at_50_digits_many_channels(power, floor, k, exponent, margin,
                                                               atten, bits, seed):
    _f_property(power, floor, k, exponent, margin, atten, bits, seed)


def _f_property(power, floor, k, exponent, margin, atten, bits, seed):
    ws = _ws(transmit_power_dbm=power, noise_floor_dbm=floor, margin_db=margin, bits=bits,
             path_loss={"K_db": k, "exponent": exponent}, attenuation=atten)
    f = interval_lambdify([X, Y, XX, XY], [_f_expr(ws)])
    rng = np.random.default_rng(seed)
    n = 24
    lo = rng.uniform(2.0, 98.0, (n, 4))
    lo[:5, :2] = 50.0 + rng.uniform(-1.5, 0.5, (5, 2))  # boxes around the base station
    w = rng.uniform(0.0, 1.0, (n, 4)) ** 3 * 4.0
    w[::7] = 0.0  # point boxes
    out = f(*[Interval(lo[:, j], lo[:, j] + w[:, j]) for j in range(4)])[0]
    for i in range(n):
        for _ in range(2):
            p = [mp.mpf(float(v)) for v in lo[i] + rng.uniform(0, 1, 4) * w[i]]
            v = _f_mp(ws, p[:2], p[2:])
            assert mp.mpf(float(out.lo[i])) <= v <= mp.mpf(float(out.hi[i])), (i, v, out[i])


def test_chord_enclosure_contains_the_chord_and_is_tight_on_small_boxes():
    b, c, r = (0.0, 0.0), (10.0, 2.0), 3.0
    expr = _chord_sympy(X, Y, tuple(sp.Rational(v) for v in b),
                        tuple(sp.Rational(v) for v in c), sp.Rational(r))
    f = interval_lambdify([X, Y], [expr])
    rng = np.random.default_rng(5)
    # random boxes, boxes straddling the tangent lines, inside the disc, at the base station
    cen = np.concatenate([rng.uniform(-5, 20, (60, 2)), [[10.0, 2.0], [0.0, 0.0],
                                                         [20.0, 4.0 + 20 * 3 / 9.8]]])
    w = np.concatenate([rng.uniform(0, 0.5, (60, 2)), np.full((3, 2), 1e-3)])
    out = f(Interval(cen[:, 0] - w[:, 0], cen[:, 0] + w[:, 0]),
            Interval(cen[:, 1] - w[:, 1], cen[:, 1] + w[:, 1]))[0]
    for i in range(cen.shape[0]):
        vals = []
        for u in rng.uniform(-1, 1, (6, 2)):
            q = [mp.mpf(float(v)) for v in cen[i] + u * w[i]]
            v = _chord_mp(q, [0, 0], [10, 2], 3)
            vals.append(v)
            assert mp.mpf(float(out.lo[i])) <= v <= mp.mpf(float(out.hi[i]))
        assert out.lo[i] >= 0.0 and out.hi[i] <= 6.0 + 1e-9  # at most the diameter
    far = f(Interval(-5.0, -4.0), Interval(10.0, 11.0))[0]
    assert far.lo == 0.0 and far.hi == 0.0  # the segment misses the disc on the whole box
    through = f(Interval(20.0, 20.0), Interval(4.0, 4.0))[0]  # the segment through the centre
    assert float(through.lo) == pytest.approx(6.0, abs=1e-12)


def test_margin_db_lowers_the_snr_by_exactly_the_margin():
    base, pess = _ws(), _ws(margin_db=6.0)
    q = np.array([[60.0, 50.0], [40.0, 70.0], [50.0, 50.0]])
    s0 = snr_sympy(base, X, Y, centred=False)
    s1 = snr_sympy(pess, X, Y, centred=False)
    for qx, qy in q:
        at = {X: sp.Rational(qx), Y: sp.Rational(qy)}
        assert (s0.subs(at) - s1.subs(at)).evalf(40) == pytest.approx(6.0, abs=1e-30)
    # the numeric channel subtracts it too: sigma^2 is that of the SNR 6 dB lower
    snr0 = DeterministicChannel.from_workspace(base).snr_db(q[:, 0], q[:, 1])
    a1 = sigma2_at(pess, q[:, 0], q[:, 1])
    ref = noise_variance(snr0 - 6.0, range_m=100.0, bits=8, shifted=True)
    assert np.allclose(a1, ref, rtol=1e-12, atol=0.0) and np.all(a1 >= sigma2_at(base, *q.T))


def test_bits_come_from_the_workspace():
    q = (np.array([90.0]), np.array([50.0]))
    lo, hi = sigma2_at(_ws(bits=4), *q, shifted=False), sigma2_at(_ws(bits=16), *q,
                                                                   shifted=False)
    assert lo[0] > hi[0]  # the quantizer floor Delta^2/12 shrinks with the bits


def _with_line(line: str) -> str:
    key = line.split(" = ")[0]
    lines = [ln for ln in scenario_text("paper-fig4").splitlines()
             if not ln.startswith(key + " ")]
    lines.insert(lines.index("[channel]") + 1, line)
    return "\n".join(lines) + "\n"


def test_a_negative_margin_exits_2_with_one_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(_with_line("margin_db = -1.0"))
    res = subprocess.run([sys.executable, "-m", "canav_verify.cli", "validate", str(path)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and not res.stdout
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].endswith("channel.margin_db: must be >= 0, got -1"), lines


@pytest.mark.parametrize("line, message", [
    ("bits = 33", "channel.bits: must be an integer in 1-32, got 33"),
    ("bits = 0", "channel.bits: must be an integer in 1-32, got 0"),
    ("transmit_power_dbm = 5000.0", "channel.transmit_power_dbm: must lie in [-1000, 1000] dB"),
    ("threshold_db = -2000.0", "channel.threshold_db: must lie in [-1000, 1000] dB"),
    ("noise_floor_dbm = 1e4", "channel.noise_floor_dbm: must lie in [-1000, 1000] dB"),
])
def test_bad_channel_values_raise_one_line_naming_the_field(line, message):
    with pytest.raises(WorkspaceError) as info:
        loads_workspace(_with_line(line))
    text = str(info.value)
    assert text.startswith(message) and "\n" not in text, text
