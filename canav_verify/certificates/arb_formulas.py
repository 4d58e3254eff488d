"""The lemmas' bounds L, T, S re-derived in arb ball arithmetic, for the independent checker.

This module deliberately shares no code with :mod:`canav_verify.certificates.formulas` (which
uses mpmath intervals): the checker recomputes every derived bound from the certified brackets in
a different arithmetic, and accepts the certificate only when each claimed side is at least as
conservative as the rigorous value computed here.

Each function returns ``(lower_ball_or_None, upper_ball_or_None)``: arb balls enclosing the
derived bound evaluated at the extreme inputs, or None where the side is infinite (unknown).
"""

from __future__ import annotations

import math

import flint
from flint import arb

__all__ = [
    "PREC_BITS",
    "ball",
    "arb_L",
    "arb_T_product",
    "arb_eq35",
    "arb_log10_S",
    "arb_sigma_max",
    "arb_eps_s",
    "ball_le",
    "ball_ge",
    "hi_ok",
    "lo_ok",
]

PREC_BITS = 128


def ball(v) -> arb:
    """An exact ball for a finite double, an enclosure for a decimal string; balls pass."""
    if isinstance(v, arb):
        return v
    if isinstance(v, str):
        return arb(v)
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"value: cannot make a ball of {v!r}")
    return arb(v)


def ball_le(x: float, b: arb) -> bool:
    """``x <= every point of b`` (certainly)."""
    return bool(arb(x) <= b.lower())


def ball_ge(x: float, b: arb) -> bool:
    """``x >= every point of b`` (certainly)."""
    return bool(arb(x) >= b.upper())


class _Prec:
    def __enter__(self):
        self.old = flint.ctx.prec
        flint.ctx.prec = PREC_BITS

    def __exit__(self, *exc):
        flint.ctx.prec = self.old


def arb_L(h_lo: float, h_hi: float, *, n_robots: int, R, r_s):
    """``L = 2 sqrt(N) (2R - r_s) / (3 sqrt(inf h))`` at ``h_hi`` (lower side) and ``h_lo``."""
    with _Prec():
        c = 2 * arb(n_robots).sqrt() * (2 * ball(R) - ball(r_s)) / 3
        lo = None if h_hi == math.inf else c / ball(h_hi).sqrt()
        hi = None if h_lo <= 0 else c / ball(h_lo).sqrt()
        return lo, hi


def arb_T_product(sup_J, inf_grad_J, factor):
    """``(sup J / inf ||grad J||) * factor`` at its extreme inputs."""
    (j_lo, j_hi), (g_lo, g_hi), (f_lo, f_hi) = sup_J, inf_grad_J, factor
    with _Prec():
        hi = None
        if g_lo > 0 and j_hi != math.inf and (isinstance(f_hi, arb) or f_hi != math.inf):
            hi = ball(j_hi) / ball(g_lo) * ball(f_hi)
        lo = None
        positive = j_lo > 0 and (isinstance(f_lo, arb) and f_lo > 0 or
                                 not isinstance(f_lo, arb) and f_lo > 0)
        if g_hi <= 0 and positive:
            lo = math.inf  # inf ||grad J|| = 0 is attained: T is infinite
        elif g_hi != math.inf and positive:
            lo = ball(j_lo) / ball(g_hi) * ball(f_lo)
        return lo, hi


def arb_eq35(*, R, n_robots: int, n_obstacles: int, epsilon) -> arb:
    """Eq 35: ``2RN/eps (sqrt(2)(N-1) + 2M' + 1)``."""
    with _Prec():
        N = arb(n_robots)
        return 2 * ball(R) * N / ball(epsilon) * (arb(2).sqrt() * (N - 1) + 2 * n_obstacles + 1)


def arb_log10_S(ib: float, t: float, sj: float, sb: float, sx: float, kappa):
    """``log10 S`` of Lemma 6 at one corner of its inputs, or +-inf as a float.

    ``S = ib^2 max(kappa - t, 0)^2 / (kappa^2 [sj^kappa + sb]^(1 + 1/kappa) sx)``.
    """
    with _Prec():
        if ib <= 0 or math.inf in (t, sj, sb):
            return -math.inf
        k = ball(kappa)
        margin = k - ball(t)
        if not margin > 0:
            if margin <= 0:
                return -math.inf
            return None  # the sign of kappa - T is not decided at this precision
        if sx == 0:
            return math.inf
        if sx == math.inf:
            return -math.inf
        a = k * ball(sj).log()
        b = ball(sb).log()
        m = a if a > b else b
        if not (a > b or b >= a):
            m = a.union(b)
        log_D = m + ((a - m).exp() + (b - m).exp()).log()
        ln_S = 2 * ball(ib).log() + 2 * margin.log() - 2 * k.log() - (1 + 1 / k) * log_D
        ln_S = ln_S - ball(sx).log()
        return ln_S / arb(10).log()


def arb_sigma_max(Phi) -> arb:
    """Largest singular value of a 2x2 matrix, ``sqrt((s + sqrt(s^2 - 4 det^2)) / 2)``."""
    with _Prec():
        (a, b), (c, d) = ((ball(v) for v in row) for row in Phi)
        s = a * a + b * b + c * c + d * d
        det = a * d - b * c
        disc = (s * s - 4 * det * det).nonnegative_part()
        return ((s + disc.sqrt()) / 2).nonnegative_part().sqrt()


def arb_eps_s(*, obstacles, robot_radii, r_s, region_center, region_radius):
    """Lemma 5's ``eps_s`` over the target-region disc, or None without obstacles."""
    if not obstacles:
        return None
    with _Prec():
        rmax = ball(max(robot_radii))
        rs = ball(r_s)
        out = None
        for ox, oy, orad in obstacles:
            dx = ball(ox) - ball(region_center[0])
            dy = ball(oy) - ball(region_center[1])
            dmin = ((dx * dx + dy * dy).sqrt() - ball(region_radius)).nonnegative_part()
            gap = dmin - rs
            sq = gap * gap
            if not gap > 0:
                sq = arb(0).union(sq)
            val = sq - (rmax + ball(orad)) * (rmax + ball(orad))
            out = val if out is None else _ball_min(out, val)
        return out


def _ball_min(a: arb, b: arb) -> arb:
    if a < b:
        return a
    if b < a:
        return b
    return a.union(b)


def lo_ok(claimed: float, rigorous) -> bool:
    """The claimed lower side is <= the rigorous value (a ball, a float, or None = -inf)."""
    if claimed == -math.inf:
        return True
    if rigorous is None:
        return False
    if isinstance(rigorous, float):
        return claimed <= rigorous
    return ball_le(claimed, rigorous)


def hi_ok(claimed: float, rigorous) -> bool:
    """The claimed upper side is >= the rigorous value (None = +inf)."""
    if claimed == math.inf:
        return True
    if rigorous is None:
        return False
    if isinstance(rigorous, float):
        return claimed >= rigorous
    return ball_ge(claimed, rigorous)
