"""The communication-noise receiver (eqs 50-51): noise variance as a function of SNR.

Model (after the communication-noise analysis of Mostofi and Murray, where bit errors of a
quantized estimate become an additive noise ``c_j`` of covariance ``sigma_j^2 I``, eq 50):

Each coordinate of the position estimate lies in the workspace's range ``[c - R, c + R]``
(length ``2R``) and is sent with a ``b``-bit uniform quantizer, step ``Delta = 2R / 2^b``, as a
natural binary code over an uncoded BPSK link (QPSK with Gray mapping has the same per-bit
error rate). With the SNR per bit ``gamma = 10^(SNR/10)`` the bit error probability is

    P_b = Q(sqrt(2 gamma)) = erfc(sqrt(gamma)) / 2.

Derivation of ``sigma^2``. Write the transmitted index ``k = sum_i beta_i 2^i`` and let bit ``i``
flip independently with probability ``P_b`` (``eps_i = 1``). The received index is off by
``sum_i eps_i (1 - 2 beta_i) 2^i``. With the quantizer cells equally likely the bits ``beta_i``
are independent fair bits, independent of the flips, so ``E[(1 - 2 beta_i)(1 - 2 beta_j)] =
delta_ij`` and the error has mean 0 and variance ``P_b sum_i 4^i = P_b (4^b - 1) / 3`` (in
cells). The quantization error is uniform on a cell, variance ``Delta^2 / 12``, zero mean and
uncorrelated with the channel error. Hence, per coordinate,

    sigma^2(SNR) = Delta^2 / 12 + P_b (4^b - 1) Delta^2 / 3
                 = Delta^2 / 12 + P_b (4 R^2 - Delta^2) / 3.

Checks: ``P_b -> 0`` gives the quantizer floor ``Delta^2 / 12``; ``P_b = 1/2`` (no information)
gives ``Delta^2/12 + (4R^2 - Delta^2)/6``, about ``2R^2/3``, twice the variance of a uniform
coordinate, as for an independent uniform guess.

The objective of eq 51 uses ``f(q) = alpha (||q - x|| - r_s)^2 + sigma^2(SNR(q)) - Delta^2/12``:
the constant shift makes ``f >= 0`` (``P_b >= 0``) without moving its minimisers, the desired
set ``Q`` of eq 50's text.

Random terms: the symbolic builders (:func:`snr_sympy`, :func:`sigma2_sympy`) take only the
deterministic part of the SNR (path loss and obstacle shadowing). Log-normal shadowing and fading
exist only as seeded node values with bilinear interpolation; a symbolic form would be a
piecewise-bilinear function over every grid cell, so they are excluded from the symbolic model
(a pessimistic constant ``margin_db`` can be subtracted instead) and handled by the numpy
functions, which accept an :class:`~canav_verify.channel.snrmap.SnrMap`.

The number of bits is the workspace's ``channel.bits`` (default 8, 1-32); the functions that
take a workspace use it unless ``bits`` is given. ``channel.margin_db`` (default 0) is subtracted
from the SNR everywhere (the numeric channel and the symbolic builders).
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp
from scipy.special import erfc

from canav_verify.channel.snr_model import DeterministicChannel
from canav_verify.errors import ArgumentError
from canav_verify.workspace import Workspace

__all__ = [
    "DEFAULT_BITS",
    "bit_error_probability",
    "noise_variance",
    "quantizer_step",
    "sigma2_at",
    "objective_f",
    "snr_sympy",
    "sigma2_sympy",
    "sigma2_for_spec",
]

DEFAULT_BITS = 8


def _check_bits(bits) -> int:
    if isinstance(bits, bool) or not isinstance(bits, int) or not 1 <= bits <= 52:
        raise ArgumentError(f"bits: must be an integer in [1, 52], got {bits!r}")
    return bits


def quantizer_step(range_m: float, bits: int = DEFAULT_BITS) -> float:
    """``Delta = range / 2^bits`` (m) of the uniform quantizer."""
    if not range_m > 0:
        raise ArgumentError(f"range_m: must be > 0, got {range_m!r}")
    return float(range_m) / 2.0 ** _check_bits(bits)


def bit_error_probability(snr_db):
    """Uncoded BPSK (or Gray QPSK) bit error rate ``erfc(sqrt(10^(SNR/10))) / 2``."""
    gamma = 10.0 ** (np.asarray(snr_db, dtype=float) / 10.0)
    return 0.5 * erfc(np.sqrt(gamma))


def noise_variance(snr_db, *, range_m: float, bits: int = DEFAULT_BITS, shifted: bool = False):
    """Communication-noise variance per coordinate ``sigma^2(SNR)`` (m^2), see module docs.

    Parameters
    ----------
    snr_db : array_like
    range_m : float
        Length of the quantized coordinate range (``2 R``).
    bits : int
    shifted : bool
        Subtract the quantizer floor ``Delta^2 / 12``.
    """
    delta = quantizer_step(range_m, bits)
    pb = bit_error_probability(snr_db)
    floor = 0.0 if shifted else delta * delta / 12.0
    return floor + pb * (range_m * range_m - delta * delta) / 3.0


def _range(ws: Workspace) -> float:
    return 2.0 * float(ws.workspace.radius)


def _bits(ws: Workspace, bits) -> int:
    return ws.channel.bits if bits is None else bits


def sigma2_at(ws: Workspace, qx, qy, *, snr_map=None, bits: int | None = None,
              shifted: bool = True):
    """``sigma^2`` at robot positions (file frame); the full model when ``snr_map`` is given.

    Without ``snr_map`` only the deterministic SNR is used (as in :func:`sigma2_sympy`); both
    include ``channel.margin_db``. ``bits`` defaults to ``channel.bits``.
    """
    snr = (DeterministicChannel.from_workspace(ws).snr_db(qx, qy) if snr_map is None
           else snr_map.snr_at(qx, qy))
    return noise_variance(snr, range_m=_range(ws), bits=_bits(ws, bits), shifted=shifted)


def objective_f(ws: Workspace, q, x, *, snr_map=None, bits: int | None = None):
    """``f(q) = alpha (||q - x|| - r_s)^2 + sigma^2(SNR(q)) - Delta^2/12`` (eq 51), file frame.

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Robot positions.
    x : array_like, shape (2,) or (..., 2)
        Target position.
    """
    q = np.asarray(q, dtype=float)
    x = np.asarray(x, dtype=float)
    dist = np.hypot(q[..., 0] - x[..., 0], q[..., 1] - x[..., 1])
    a, r_s = float(ws.sensing.alpha), float(ws.sensing.r_s)
    return a * (dist - r_s) ** 2 + sigma2_at(ws, q[..., 0], q[..., 1], snr_map=snr_map,
                                             bits=bits, shifted=True)


# ------------------------------------------------------------------------------ SymPy builders
def _q(v) -> sp.Rational:
    """Exact rational of a float's shortest decimal (``0.3 -> 3/10``)."""
    return sp.Rational(repr(float(v)))


def _chord_sympy(X, Y, b, c, r):
    """Closed-form chord (see ``geometry.chord_length``), with a division-free condition."""
    vx, vy = X - b[0], Y - b[1]
    wx, wy = c[0] - b[0], c[1] - b[1]
    A = vx**2 + vy**2  # ||q - q_b||^2
    B = wx * vx + wy * vy  # (c - q_b) . (q - q_b)
    disc = B**2 - A * (wx**2 + wy**2 - r**2)  # A s^2 A: > 0 iff the line cuts the disc
    L = sp.sqrt(A)
    sq = sp.sqrt(disc)
    # unevaluated Max/Min: SymPy's argument simplification costs about 0.6 s per obstacle
    mx = functools.partial(sp.Max, evaluate=False)
    mn = functools.partial(sp.Min, evaluate=False)
    inside = mx(0, mn(L, (B + sq) / L) - mx(0, (B - sq) / L))
    inside = mn(2 * r, inside)  # a chord is at most the diameter (tighter enclosures)
    # no chord while q is nearer to q_b than the disc's nearest point (rho <= |c - q_b| - r,
    # rational): boxes around the base station never evaluate the division by L there
    gap = sp.sqrt(wx**2 + wy**2) - r
    rho = sp.floor(gap * 2**20) / 2**20 if gap > 0 else sp.Integer(0)
    near = [(sp.Integer(0), A < rho**2)] if rho > 0 else []
    return sp.Piecewise(*near, (inside, sp.And(A > 0, disc > 0)), (0, True))


def snr_sympy(ws: Workspace, qx, qy, *, centred: bool = True, include_shadowing: bool = True,
              margin_db: float | None = None) -> sp.Expr:
    """Deterministic SNR (dB) at ``(qx, qy)`` as a SymPy expression, exact coefficients.

    Parameters
    ----------
    ws : Workspace
    qx, qy : sympy.Expr
        Robot coordinates; in the paper's centred frame when ``centred`` (the symbolic model's
        convention), else in the file's frame.
    include_shadowing : bool
        Include ``-sum_k a_k chord_k``. The chord is continuous but not differentiable where the
        segment from the base station touches an obstacle tangentially (there its derivative is
        unbounded) or ends on an obstacle's rim; path loss has a kink at ``near_field_m``.
    margin_db : float, optional
        Pessimistic allowance subtracted for the random terms, which are not symbolic; default
        ``channel.margin_db``.
    """
    ch = ws.channel
    margin_db = ch.margin_db if margin_db is None else margin_db
    cx, cy = (_q(v) for v in ws.workspace.center)
    X, Y = (qx + cx, qy + cy) if centred else (qx, qy)
    b = tuple(_q(v) for v in ws.base_station.position)
    dist = sp.sqrt((X - b[0]) ** 2 + (Y - b[1]) ** 2)
    pl = ch.path_loss
    snr = (_q(ch.transmit_power_dbm) + _q(pl.K_db) - _q(ch.noise_floor_dbm) - _q(margin_db)
           - 10 * _q(pl.exponent) * sp.log(sp.Max(dist, _q(pl.near_field_m), evaluate=False), 10))
    if include_shadowing:
        for o in ws.obstacles:
            if o.attenuation_db_per_m > 0:
                c = tuple(_q(v) for v in o.center)
                snr -= _q(o.attenuation_db_per_m) * _chord_sympy(X, Y, b, c, _q(o.radius))
    return snr


def sigma2_sympy(ws: Workspace, qx, qy, *, centred: bool = True, bits: int | None = None,
                 shifted: bool = True, include_shadowing: bool = True,
                 margin_db: float | None = None) -> sp.Expr:
    """``sigma^2(SNR(q))`` (m^2) as a SymPy expression (deterministic SNR, see module docs).

    With ``shifted`` (default) the quantizer floor ``Delta^2/12`` is left out, so that
    ``alpha (||q - x|| - r_s)^2 + sigma2_sympy`` is the ``f`` of eq 51 as documented. ``bits``
    and ``margin_db`` default to the workspace's ``channel.bits`` and ``channel.margin_db``.
    """
    bits = _check_bits(_bits(ws, bits))
    rng = 2 * _q(ws.workspace.radius)
    delta = rng / 2**bits
    snr = snr_sympy(ws, qx, qy, centred=centred, include_shadowing=include_shadowing,
                    margin_db=margin_db)
    # sqrt(10^(SNR/10)) written as 10^(SNR/20): SymPy's sqrt of a power simplifies the exponent
    # (signsimp over every Max of the chords), which took about 5 s per robot
    pb = sp.erfc(sp.Pow(10, snr / 20)) / 2
    out = pb * (rng**2 - delta**2) / 3
    return out if shifted else delta**2 / 12 + out


def sigma2_for_spec(ws: Workspace, **options):
    """A callable ``(qx, qy) -> sympy.Expr`` in the centred frame, for ``ModelSpec(sigma2=...)``.

    ``options`` are those of :func:`sigma2_sympy` (``centred`` is forced to True).
    """
    options.pop("centred", None)
    return functools.partial(sigma2_sympy, ws, centred=True, **options)

