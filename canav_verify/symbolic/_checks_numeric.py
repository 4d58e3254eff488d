"""Numeric identity checks at 50 digits (internal): eqs 18, 20, 28, 29, 30, 38-43, 47.

Left sides come from :class:`~canav_verify.symbolic._bench.Bench` (``sympy.diff`` of the
definitions), right sides are assembled from the same primitives exactly as printed. Points are
built by :mod:`canav_verify.symbolic._points` so that each identity's hypotheses hold.
"""

from __future__ import annotations

from functools import lru_cache

import mpmath as mp
import numpy as np
import sympy as sp

from canav_verify.errors import CanavError
from canav_verify.symbolic import _points
from canav_verify.symbolic._bench import Bench, eta
from canav_verify.symbolic._identity_verdicts import TOLERANCE, compare
from canav_verify.symbolic._statements import NOTES, STATEMENTS
from canav_verify.symbolic.codegen import mpmath_function
from canav_verify.symbolic.model import build_model
from canav_verify.symbolic.spec import ModelSpec


@lru_cache(maxsize=1)
def bench() -> Bench:
    """The shared brute-force bench (compiled once per process)."""
    return Bench()


def _rng(seed, tag):
    return np.random.default_rng([seed, tag])


def _point(p, q, x, kappa=None, **extra):
    out = dict(p)
    out.update(zip(("q0x", "q0y", "q1x", "q1y"), q, strict=True))
    out.update(zip(("xx", "xy"), x, strict=True))
    if kappa is not None:
        out["kappa"] = kappa
    out.update(extra)
    return out


def _dot(a, b):
    return mp.fsum(x * y for x, y in zip(a, b, strict=True))


def _quad(v, H):
    return mp.fsum(v[a] * H[a][c] * v[c] for a in range(len(v)) for c in range(len(v)))


def _outer(a, b):
    return [[x * y for y in b] for x in a]


def _lin(*terms):
    """``sum c_k M_k`` for nested lists ``M_k``."""
    c0, M0 = terms[0]
    if not isinstance(M0, list):
        return mp.fsum(c * M for c, M in terms)
    return [_lin(*((c, M[i]) for c, M in terms)) for i in range(len(M0))]


def _kappa(rng, lo, hi):
    return _points._u(rng, lo, hi)


@lru_cache(maxsize=1)
def _three_robots():
    """``(args, f)``: ``f(q, d01, d02, d12, nu, delta) -> (||B||^2, h_printed, h_active)``
    for N = 3 robots (B of eq 16 differentiated by SymPy from the Piecewise g of eq 15)."""
    m = build_model(ModelSpec.symbolic(3, 0))
    gsum = sp.Add(*m.g_piecewise.values())
    B = [sp.diff(gsum, v) for v in m.q]
    d = [m.spec.d[k] for k in ((0, 1), (0, 2), (1, 2))]
    args = (*m.q, *d, m.spec.nu, m.delta)
    return mpmath_function(args, [sp.Add(*(c**2 for c in B)), m.h_printed(), m.h_active])


def eq18(seed, n):
    """N = 3: pair (0, 1) in D(q) (so D(q) is not empty, as Lemma 1 requires) and pair (0, 2)
    at distance d_02 - delta/2 (active in B, absent from D(q))."""
    rng, f, cases, active_ok = _rng(seed, 18), _three_robots(), [], True
    for _ in range(n):
        delta = _points._u(rng, 0.2, 1.0)
        nu = _points._u(rng, 1, 20)
        d = [_points._u(rng, 4, 6) for _ in range(3)]
        while True:
            q0 = _points._in_disc(rng, 10)
            a1, a2 = _points._u(rng, 0, 2 * mp.pi), _points._u(rng, 0, 2 * mp.pi)
            r1 = d[0] - delta - _points._u(rng, 0.05, 0.5)
            r2 = d[1] - delta / 2
            q1 = (q0[0] + r1 * mp.cos(a1), q0[1] + r1 * mp.sin(a1))
            q2 = (q0[0] + r2 * mp.cos(a2), q0[1] + r2 * mp.sin(a2))
            if (q1[0] - q2[0]) ** 2 + (q1[1] - q2[1]) ** 2 > 9:  # robots of radius <= 1.5
                break
        q = (*q0, *q1, *q2)
        b2, h_pr, h_act = f(*q, *d, nu, delta)
        point = dict(zip(("q0x", "q0y", "q1x", "q1y", "q2x", "q2y"), q, strict=True))
        point.update({"d_01": d[0], "d_02": d[1], "d_12": d[2], "nu": nu, "delta": delta})
        cases.append((point, b2, 9 * nu**2 * h_pr))
        active_ok &= abs(b2 - 9 * nu**2 * h_act) <= TOLERANCE * (1 + abs(b2))
    tail = (" With every active pair (Model.h_active) the two sides agree at every checked "
            "point." if active_ok else " Model.h_active also differs (see the tests).")
    return compare(cases, equation="eq 18", statement=STATEMENTS["eq 18"],
                   note=NOTES["eq 18"] + tail)


def eq20(seed, n):
    rng, B, cases = _rng(seed, 20), bench(), []
    for _ in range(n):
        p = _points.params(rng)
        q, x = _points.global_min(rng, p)
        H = B.at(p, q, x)["hJ"]
        want = [[mp.mpf(0)] * 4 for _ in range(4)]
        for i in range(2):
            rh = ((q[2 * i] - x[0]) / p["r_s"], (q[2 * i + 1] - x[1]) / p["r_s"])
            for a in range(2):
                for c in range(2):
                    want[2 * i + a][2 * i + c] = 2 * rh[a] * rh[c]
        cases.append((_point(p, q, x), H, want))
    return compare(cases, equation="eq 20", statement=STATEMENTS["eq 20"], note=NOTES["eq 20"])


def eq28(seed, n):
    rng, B, cases = _rng(seed, 28), bench(), []
    for _ in range(n):
        p = _points.params(rng)
        kappa = _kappa(rng, 1, 20)
        q, x = _points.interior(rng, p)
        v = B.at(p, q, x, kappa)
        D = v["J"] ** kappa + v["beta"]
        rhs = [(kappa * v["beta"] * gj - v["J"] * gb) / (kappa * D ** (1 + 1 / kappa))
               for gj, gb in zip(v["gJ"], v["gbeta"], strict=True)]
        cases.append((_point(p, q, x, kappa), v["gphi"], rhs))
        qd, xd = _points.global_min(rng, p)
        cases.append((_point(p, qd, xd, kappa), B.at(p, qd, xd, kappa)["gphi"], [0] * 4))
    return compare(cases, equation="eq 28", statement=STATEMENTS["eq 28"],
                   note=NOTES["eq 28"] + " Checked at interior points and at global minima.")


def eq29(seed, n):
    rng, B, cases, psd = _rng(seed, 29), bench(), [], True
    for _ in range(n):
        p = _points.params(rng)
        kappa = _kappa(rng, 2, 10)
        q, x = _points.global_min(rng, p)
        v = B.at(p, q, x, kappa, hessian=True)
        rhs = _lin((v["beta"] ** (-1 / kappa), v["hJ"]))
        psd &= min(mp.eigsy(mp.matrix(rhs))[0]) >= -TOLERANCE
        cases.append((_point(p, q, x, kappa), v["hphi"], rhs))
    res = compare(cases, equation="eq 29", statement=STATEMENTS["eq 29"], note=NOTES["eq 29"])
    if res.holds and not psd:
        raise CanavError("eq 29: equality holds but the Hessian is not PSD (unexpected)")
    return res


def eq30(seed, n):
    rng, B, cases = _rng(seed, 30), bench(), []
    for _ in range(n):
        p = _points.params(rng)
        kappa = _kappa(rng, 1, 10)
        q, x = _points.boundary(rng, p)
        v = B.at(p, q, x, kappa)
        rhs = [-(v["J"] ** -kappa) / kappa * v["bbar"] * g for g in v["gbij"]]
        if _dot(rhs, rhs) == 0:
            raise CanavError("eq 30: the right side vanished at a boundary point (unexpected)")
        cases.append((_point(p, q, x, kappa), v["gphi"], rhs))
    return compare(cases, equation="eq 30", statement=STATEMENTS["eq 30"], note=NOTES["eq 30"])


@lru_cache(maxsize=8)
def critical_points(seed, n, tag):
    """``n`` seeded critical points of phi: ``(p, q, x, kappa, values with hess phi)``."""
    rng, B, out = _rng(seed, tag), bench(), []
    for _ in range(n):
        p, q, x, kappa = _points.critical(rng, _points.params(rng), B.G)
        v = B.at(p, q, x, kappa, hessian=True)
        scale = mp.fsum(abs(g) for g in v["gJ"]) * v["beta"] ** (-1 / kappa)
        if mp.fsum(abs(g) for g in v["gphi"]) > TOLERANCE * scale:
            raise CanavError("constructed point is not critical (internal error)")
        out.append((p, q, x, kappa, v))
    return tuple(out)


def _lemma5(v, kappa, eta_v):
    """Both sides of eqs 39 and 41 at a critical point, plus the corrected forms."""
    J, beta, bij, bbar = v["J"], v["beta"], v["bij"], v["bbar"]
    D = J**kappa + beta
    lhs = kappa * D ** (1 + 1 / kappa) * _quad(eta_v, v["hphi"])
    e_gbij, e_gbbar = _dot(eta_v, v["gbij"]), _dot(eta_v, v["gbbar"])
    qJ, qbij, qbbar = _quad(eta_v, v["hJ"]), _quad(eta_v, v["hbij"]), _quad(eta_v, v["hbbar"])
    c = 1 - 1 / kappa
    rhs39 = (-J * bbar * qbij + kappa * beta * qJ
             + bij * (c * (J / bij) * e_gbij**2 - J * qbbar))
    gJ2 = _dot(v["gJ"], v["gJ"])
    gamma = J * bbar * (-qbij + _dot(v["gbij"], v["gJ"]) / gJ2 * qJ)
    xi = J * _dot(v["gbbar"], v["gJ"]) / gJ2 * qJ + c * (J / bij) * e_gbij**2 - J * qbbar
    fix = c * (J / bbar) * e_gbbar**2  # the term of eq 38's expansion that eqs 39/42 drop
    return dict(lhs=lhs, rhs39=rhs39, rhs41=gamma + bij * xi, fixed39=rhs39 + bij * fix,
                fixed41=gamma + bij * (xi + fix))


def eq38(seed, n):
    cases = []
    for p, q, x, kappa, v in critical_points(seed, n, 38):
        J, beta = v["J"], v["beta"]
        D = J**kappa + beta
        rhs = _lin((kappa * beta, v["hJ"]),
                   ((1 - 1 / kappa) * J / beta, _outer(v["gbeta"], v["gbeta"])),
                   (-J, v["hbeta"]))
        rhs = _lin((1 / (kappa * D ** (1 + 1 / kappa)), rhs))
        cases.append((_point(p, q, x, kappa), v["hphi"], rhs))
    return compare(cases, equation="eq 38", statement=STATEMENTS["eq 38"], note=NOTES["eq 38"])


def _eq39_41(seed, n, which):
    cases, fixed_ok = [], True
    for p, q, x, kappa, v in critical_points(seed, n, 39):
        sides = _lemma5(v, kappa, eta(p, q))
        cases.append((_point(p, q, x, kappa), sides["lhs"], sides[f"rhs{which}"]))
        err = abs(sides["lhs"] - sides[f"fixed{which}"])
        fixed_ok &= err <= TOLERANCE * (1 + abs(sides["lhs"]))
    eq = "eq 39" if which == 39 else "eqs 41-42"
    tail = (" With that term restored the two sides agree at every checked point."
            if fixed_ok else " The corrected form also differs (see the tests).")
    return compare(cases, equation=eq, statement=STATEMENTS[eq], note=NOTES[eq] + tail)


def eq40(seed, n):
    cases = []
    for p, q, x, kappa, v in critical_points(seed, n, 39):
        left = kappa * v["beta"] * _dot(v["gJ"], v["gJ"])
        mid = v["J"] * _dot(v["gbeta"], v["gJ"])
        split = [v["bij"] * a + v["bbar"] * c for a, c in zip(v["gbbar"], v["gbij"], strict=True)]
        right = v["J"] * _dot(split, v["gJ"])
        cases.append((_point(p, q, x, kappa), [left, mid], [mid, right]))
    return compare(cases, equation="eq 40", statement=STATEMENTS["eq 40"], note=NOTES["eq 40"])


def eq43(seed, n):
    rng, B, cases = _rng(seed, 43), bench(), []
    for _ in range(n):
        p = _points.params(rng)
        while True:  # robot 0 has no active pair term
            q, x = _points.interior(rng, p)
            if (q[0] - q[2]) ** 2 + (q[1] - q[3]) ** 2 > p["d_01"] ** 2:
                break
        e = eta(p, q)
        r = mp.sqrt((q[0] - x[0]) ** 2 + (q[1] - x[1]) ** 2)
        rhat = ((q[0] - x[0]) / r, (q[1] - x[1]) / r)
        lam_r = e[0] * rhat[0] + e[1] * rhat[1]
        rhs = 2 * (r - p["r_s"]) / r + 2 * p["r_s"] / r * lam_r**2
        cases.append((_point(p, q, x), _quad(e, B.at(p, q, x)["hJ"]), rhs))
    return compare(cases, equation="eq 43", statement=STATEMENTS["eq 43"], note=NOTES["eq 43"])


def eq47(seed, n):
    rng, B, cases = _rng(seed, 47), bench(), []
    for _ in range(n):
        p = _points.params(rng)
        kappa = _kappa(rng, 1, 20)
        q, x = _points.interior(rng, p)
        v = B.at(p, q, x, kappa)
        D = v["J"] ** kappa + v["beta"]
        rhs = [v["beta"] * g / D ** (1 + 1 / kappa) for g in v["gxJ"]]
        cases.append((_point(p, q, x, kappa), v["gxphi"], rhs))
    return compare(cases, equation="eq 47", statement=STATEMENTS["eq 47"], note=NOTES["eq 47"])


def all_checks(*, seed: int, n_points: int) -> list:
    """Every numeric check (call under ``mpmath.workdps``)."""
    return [eq18(seed, n_points), eq20(seed, n_points), eq28(seed, n_points),
            eq29(seed, n_points), eq30(seed, n_points), eq38(seed, n_points),
            _eq39_41(seed, n_points, 39), eq40(seed, n_points), _eq39_41(seed, n_points, 41),
            eq43(seed, n_points), eq47(seed, n_points)]
