"""Lemma 6 (eqs 48-49): ``sigma_max(Phi) < mu S(delta, epsilon, kappa)``, decided in log10.

Quantities over ``F3(delta, epsilon)``: ``inf beta' ||grad_q J||``, ``sup beta'`` and
``sup beta' ||grad_x J|| ||x||`` (x in the frame of eq 3); S also uses ``sup J`` and T of eq 32
(Lemma 4).
"""

from __future__ import annotations

import math
from fractions import Fraction

import sympy as sp

from canav_verify.certificates import arb_formulas as A
from canav_verify.certificates import formulas as F
from canav_verify.certificates.conditions._base import (
    Advice,
    Check,
    Context,
    Derived,
    Quantity,
    derived,
    echo,
    pair,
)
from canav_verify.certificates.conditions.lemma4 import F3, floored, on_F3
from canav_verify.certificates.schema import Lemma6Model
from canav_verify.certificates.verdicts import FAILS, HOLDS, INCONCLUSIVE, decide

KEY = "lemma6"
TITLE = "Lemma 6 (eq 49)"
MODEL = Lemma6Model


def quantities(prepared, *, delta, epsilon) -> list[Quantity]:
    """``inf_beta_grad_J``, ``sup_beta``, ``sup_beta_grad_x_J_norm_x`` over F3."""
    m = prepared.model
    clamp = on_F3(m, epsilon)
    gx_norm = sp.sqrt(m.grad_x_J_norm2_engine)
    off = prepared.dynamics_offset
    xx, xy = m.x
    x_norm = sp.sqrt((xx + sp.Rational(repr(float(off[0])))) ** 2
                     + (xy + sp.Rational(repr(float(off[1])))) ** 2)
    return [
        Quantity("inf_beta_grad_J", "inf", F3, lambda fl: clamp(m.beta) * floored(m, fl), 1.0,
                 "Lemma 6, eq 49: inf beta' ||grad_q J|| over F3"),
        Quantity("sup_beta", "sup", F3, clamp(m.beta), 1.0, "Lemma 6, eq 49: sup beta' over F3"),
        Quantity("sup_beta_grad_x_J_norm_x", "sup", F3, clamp(m.beta) * gx_norm * x_norm, 1.0,
                 "Lemma 6, eq 49: sup beta' ||grad_x J|| ||x|| over F3 (x in the frame of "
                 "eq 3)"),
    ]


def verdict(model: Lemma6Model) -> str:
    """``log10 sigma_max(Phi) < log10 mu + log10 S``, each side rounded outward by an ulp."""
    sig, lS = pair(model.sigma_max_Phi), pair(model.log10_S)
    if sig[1] == 0.0:
        return HOLDS if lS[0] > -math.inf else FAILS if lS[1] == -math.inf else INCONCLUSIVE
    lsig = (math.log10(sig[0]) if sig[0] > 0 else -math.inf, math.log10(sig[1]))
    lsig = (math.nextafter(lsig[0], -math.inf), math.nextafter(lsig[1], math.inf))
    mu = model.log10_mu
    rhs = (math.nextafter(mu + lS[0], -math.inf), math.nextafter(mu + lS[1], math.inf))
    return decide(lsig, "<", rhs).verdict


def derive(ctx: Context) -> Derived:
    """S of eq 49 (in log10), sigma_max(Phi) and the verdict (Lemma 6 has no findings)."""
    ws = ctx.prepared.workspace
    T32 = _T32(ctx)
    sig = F.sigma_max_bracket(ws.target.Phi)
    lS = F.log10_S_bracket(inf_beta_grad_J=ctx.bracket("inf_beta_grad_J"),
                           sup_J=ctx.bracket("sup_J"), sup_beta=ctx.bracket("sup_beta"),
                           sup_beta_grad_x_J_norm_x=ctx.bracket("sup_beta_grad_x_J_norm_x"),
                           T=T32, kappa=ws.navigation.kappa)
    model = Lemma6Model(
        log10_S=derived(*lS, "log10 of (inf beta'||grad J||)^2 max(kappa - T, 0)^2 / "
                        "(kappa^2 [(sup J)^kappa + sup beta']^(1+1/kappa) sup beta'||grad_x "
                        "J|| ||x||), derived from eq 48",
                        ["inf_beta_grad_J", "sup_J", "sup_beta", "sup_beta_grad_x_J_norm_x",
                         "sup_ratio_eq32"]),
        sigma_max_Phi=derived(*sig, "largest singular value of Phi (closed form)", []),
        log10_mu=ws.navigation.log10_mu_value, verdict="inconclusive",
        note="S covers the whole right-hand side of eq 49 divided by mu; Lemma 6 establishes "
             "d phi/dt < 0 on F3 only")
    return Derived(model.model_copy(update={"verdict": verdict(model)}))


def findings(ctx, model: Lemma6Model) -> tuple:
    """Lemma 6 reports no finding of its own."""
    return ()


def _T32(ctx) -> tuple[float, float]:
    """T of eq 32 as Lemma 4 records it (its tightest sound upper side)."""
    return pair(ctx.conditions["lemma4"].T_eq32)


def _sigma_bracket_ok(Phi, claimed) -> bool:
    """Exact rational check that ``claimed`` brackets the largest singular value of ``Phi``.

    ``sigma^2 = (s + sqrt(D)) / 2`` with ``s`` the sum of squared entries and
    ``D = s^2 - 4 det^2``; ``c <= sigma`` iff ``2c^2 - s <= sqrt(D)``, decided by squaring when
    both sides are non-negative. (Exact, so a true value that is itself a double is handled.)
    """
    (a, b), (c, d) = ((Fraction(v) for v in row) for row in Phi)
    s = a * a + b * b + c * c + d * d
    det = a * d - b * c
    D = s * s - 4 * det * det

    def le_sigma(x: float) -> bool:  # x <= sigma
        if x <= 0:
            return True
        t = 2 * Fraction(x) ** 2 - s
        return t <= 0 or t * t <= D

    def ge_sigma(x: float) -> bool:  # x >= sigma
        if x == math.inf:
            return True
        if x < 0:
            return False
        t = 2 * Fraction(x) ** 2 - s
        return t >= 0 and t * t >= D

    lo, hi = claimed
    return le_sigma(lo) and ge_sigma(hi)


def recheck(ctx, model: Lemma6Model) -> list[Check]:
    """sigma_max(Phi) checked exactly, S re-derived in arb, the verdict re-decided."""
    ws = ctx.prepared.workspace
    kappa = ws.navigation.kappa
    got_sig = pair(model.sigma_max_Phi)
    out = [echo(KEY, "log10_mu", model.log10_mu, ws.navigation.log10_mu_value),
           Check("lemma6:sigma_max_Phi", _sigma_bracket_ok(ws.target.Phi, got_sig),
                 f"recorded {got_sig}")]
    T32 = _T32(ctx)
    ib, sJ = ctx.bracket("inf_beta_grad_J"), ctx.bracket("sup_J")
    sb, sx = ctx.bracket("sup_beta"), ctx.bracket("sup_beta_grad_x_J_norm_x")
    lS = pair(model.log10_S)
    s_lo = A.arb_log10_S(ib[0], T32[1], sJ[1], sb[1], sx[1], kappa)
    s_hi = A.arb_log10_S(ib[1], T32[0], sJ[0], sb[0], sx[0], kappa)
    ok_lo = lS[0] == -math.inf or (s_lo is not None and A.lo_ok(lS[0], s_lo))
    ok_hi = lS[1] == math.inf or (s_hi is not None and A.hi_ok(lS[1], s_hi))
    out.append(Check("lemma6:log10_S", ok_lo and ok_hi, f"recorded {lS}"))
    v = verdict(model)
    out.append(Check("lemma6:verdict", v == model.verdict,
                     f"recorded {model.verdict}, re-derived {v}"))
    return out


def advice(model: Lemma6Model, quantities, fmt, *, n_robots: int, epsilon: float) -> Advice:
    """What ``log10 mu`` would make Lemma 6 hold."""
    lo, hi = pair(model.log10_S)
    _, s_hi = pair(model.sigma_max_Phi)
    lmu = float(model.log10_mu)
    v = model.verdict
    if v == "holds":
        hint = "holds: μ S exceeds σ_max(Φ) on the sound sides"
    elif lo == -math.inf:
        hint = ("no μ can be certified: the sound lower side of S is 0 (log10 S = -inf); "
                "Lemma 4 must hold first (κ > T) and inf β′‖∇_q J‖ needs a positive lower side")
    else:
        need = math.log10(s_hi) - lo if s_hi > 0 else -math.inf
        if need == -math.inf:
            hint = "σ_max(Φ) = 0: any μ > 0 with S > 0 would hold"
        elif v == "fails":
            hint = f"log10 μ > {fmt.up(need)} would hold (sound side of S)"
        else:
            hint = (f"inconclusive: log10 μ = {fmt.point(lmu)} in the gap; log10 μ > "
                    f"{fmt.up(need)} would hold (sound side), or raise the budget")
    return Advice(TITLE, "σ_max(Φ) < μ S(δ, ε, κ)", "log10 S", (lo, hi), "log10 μ", lmu, hint)
