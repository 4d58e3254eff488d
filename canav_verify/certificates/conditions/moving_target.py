"""Moving target: the smallest gain for which psi decreases on F3, per control law (issue 18).

On the interior of F', ``phi^kappa = sigmoid(kappa psi)`` with ``psi = ln J - ln(beta') / kappa``,
so every law of the form ``u = -mu c(q, x) grad_q psi`` with ``c > 0`` gives, with the target
dynamics ``x_dot = Phi x`` of eq 3 (``beta'`` does not depend on ``x``)::

    d psi / dt = -mu c ||grad_q psi||^2 + (grad_x J)^T Phi x / J.

Hence ``d psi/dt < 0`` on F3 for every target position of the region when
``mu > sup_F3 R / c`` with::

    R = J (grad_x J)^T Phi x / ||grad_q J - (J / kappa) grad_q beta' / beta'||^2

(``J ||grad_q psi||^2 = ||grad_q J - (J/kappa) grad beta'/beta'||^2 / J``). The three laws:

* ``psi``: ``c = 1``;
* ``scheduled`` (the paper's footnote 3): ``c = phi``, and ``phi >= delta / ((sup J)^kappa +
  sup beta')^(1/kappa)`` on F3 for one robot (for a team F3 holds points with ``J < delta``, so
  only ``phi > 0`` is known and the sound side is infinite, see :func:`J_floor`);
* ``paper`` (``u = -mu grad phi``): ``c = phi (1 - w)`` with ``1 - w = beta'/(J^kappa + beta')
  >= epsilon^P / ((sup J)^kappa + sup beta')`` on F3 (``P`` factors ``beta'_ij >= epsilon``).

``sup R`` is bounded through the bracket of ``R0 = J (grad_x J)^T Phi x / ||grad_q J||^2`` over F3
(the exact ``Phi``, no ``sigma_max`` relaxation, ``||grad_q J||`` floored by the proved
``inf_grad_J``) and Lemma 4's sound T of eq 32: ``||grad_q J - (J/kappa) grad beta'/beta'|| >=
||grad_q J|| (1 - T/kappa)`` on F3, so ``sup R <= max(0, sup R0) / (1 - T/kappa)^2`` when
``kappa > T``. Each law's ``log10 mu_min`` has the sound upper side ``log10 sup R - log10 inf c``
and the witness lower side ``log10 R(w) - log10 c(w)`` (60 digits, rounded down) at the law's
own witness ``w``: the better of ``sup R0``'s witness and the point of the law's own search
(:mod:`.law_witness`, issue 16), recorded per law; ``sup R``'s witness side is ``R`` at the psi
law's point. The checker re-derives each in arb at the recorded point, which must be certainly
in F3. This is a statement about
where the Lyapunov function decreases while the target is in the region, not a convergence
theorem.

The speed cap ``simulation.v_max`` (the psi and scheduled laws): ``u = -min(mu c ||grad psi||,
v_max) grad psi / ||grad psi||``. Where the cap does not bind the bound above applies; where it
binds, ``d psi/dt = -v_max ||grad psi|| + (grad_x J)^T Phi x / J < 0`` iff ``v_max > V`` with::

    V = (grad_x J)^T Phi x / ||grad_q J - (J/kappa) grad beta'/beta'||      (m/s)

(``J ||grad_q psi||`` is that norm), bounded like ``R``: ``sup V <= max(0, sup V0) / (1 -
T/kappa)`` with ``V0 = (grad_x J)^T Phi x / ||grad_q J||`` (for one robot ``V0 <= ||Phi x||``, the
target's speed). So a capped law needs ``mu > mu_min`` and ``v_max > sup V``; the certificate
records ``speed_cap`` with both sides of ``sup V``, and the verdict of a capped law is the
conjunction.
The paper's Lemma 6 stays as printed, in :mod:`.lemma6`.

Where no gain works (item 2 of issue 18): at a critical point ``q*`` of ``psi(., x)`` every law
has ``u = 0``, so ``d psi/dt = (grad_x J)^T Phi x / J`` whatever ``mu``. The condition's own
prover (:data:`PROVER`, :mod:`.moving_witness`) proves such a point in F3 with
``(grad_x J)^T Phi x > 0`` from the navigation record's numerical critical points (Krawczyk,
interval enclosures); then every law's ``log10 mu_min`` is ``[+inf, +inf]`` and fails, with an
``unmeetable`` finding, and the checker re-proves the box in arb. Without a proof the sound side
stays what it is (``+inf`` for a team: T is infinite) and the finding says inconclusive.

For a team the scheduled and paper laws can fail without a critical point (rays, issue 16):
near two robots on the sensing ring exactly ``d_ij`` apart (``J = 0``, in F_d) F3 holds points
where ``R / c >= c_lower / t`` (:mod:`.law_ray`, re-proved by the checker); those laws' ``log10
mu_min`` is then ``[+inf, +inf]`` and fails, with a ``moving-target-law-unbounded`` finding.
"""

from __future__ import annotations

import math
from fractions import Fraction
from types import SimpleNamespace

import mpmath
import numpy as np
import sympy as sp
from flint import arb

from canav_verify.certificates import arb_formulas as A
from canav_verify.certificates.conditions._base import (
    Advice,
    Check,
    Context,
    Derived,
    Quantity,
    num,
    pair,
    unnum,
)
from canav_verify.certificates.conditions.lemma4 import F3, floored, on_F3
from canav_verify.certificates.conditions.noise_goal import is_noise
from canav_verify.certificates.exact_forms import speed_cap_one_robot
from canav_verify.certificates.schema import DerivedModel, FindingModel, LawGainModel, WitnessModel
from canav_verify.certificates.schema import MovingTargetModel as MODEL
from canav_verify.certificates.verdicts import FAILS, HOLDS, combine, decide
from canav_verify.errors import CanavError
from canav_verify.symbolic.spec import exact

KEY = "moving_target"
PROVER = "canav_verify.certificates.conditions.moving_witness:prove"
WEIGHT = 0.05
"""The prover's (unused) share of the time budget: a few interval evaluations."""
TITLE = "Moving target (psi decreases on F3)"
LAWS = ("psi", "scheduled", "paper")
LAW_C = {"psi": "c = 1", "scheduled": "c = phi (footnote 3)",
         "paper": "c = phi (1 - w), w = J^kappa / (J^kappa + beta') (u = -mu grad phi)"}
RATIO = "sup_moving_target_R0"
SPEED = "sup_moving_target_V0"
STATIC_TEXT = "static target: Lemma 6 holds trivially"
UNREALISTIC_LOG10_MU = 12.0
"""A gain above ``10^12`` is reported as one no robot has."""

__all__ = ["KEY", "LAWS", "MODEL", "PROVER", "TITLE", "WEIGHT", "advice", "derive", "findings", "quantities",
           "recheck", "static"]


def static(ws) -> bool:
    """``Phi = 0``: the target does not move."""
    return all(float(v) == 0.0 for row in ws.target.Phi for v in row)


def _phi_x(prepared):
    m, ws = prepared.model, prepared.workspace
    off = prepared.dynamics_offset
    xt = [m.x[k] + sp.Rational(repr(float(off[k]))) for k in range(2)]
    Phi = [[sp.Rational(repr(float(v))) for v in row] for row in ws.target.Phi]
    return [Phi[r][0] * xt[0] + Phi[r][1] * xt[1] for r in range(2)]


def _numerator(prepared):
    """``(grad_x J)^T Phi x`` (x in the frame of eq 3)."""
    gx, Phix = prepared.model.grad_x_J_engine, _phi_x(prepared)
    return gx[0] * Phix[0] + gx[1] * Phix[1]


def ratio_expression(prepared, *, epsilon):
    """``R = J (grad_x J)^T Phi x / ||grad_q J - (J/kappa) grad beta'/beta'||^2`` on F3."""
    m, ws = prepared.model, prepared.workspace
    kappa = exact(ws.navigation.kappa, "navigation.kappa")
    D = [g - m.J / kappa * b for g, b in zip(m.grad_q_J_engine, m.grad_beta_over_beta,
                                             strict=True)]
    return on_F3(m, epsilon)(m.J * _numerator(prepared) / sp.Add(*(d**2 for d in D)))


def quantities(prepared, *, delta, epsilon) -> list[Quantity]:
    """``sup_moving_target_R0`` over F3; nothing for a static target."""
    if static(prepared.workspace):
        return []
    m = prepared.model
    num_ = _numerator(prepared)
    cap = speed_cap_one_robot(m, _phi_x(prepared))  # issue 16: |V0| <= ||Phi x|| (N = 1)

    def v0(fl):
        v = num_ / floored(m, fl)
        return v if cap is None else (v, sp.Min(cap, v))

    return [Quantity(RATIO, "sup", F3, lambda fl: m.J * num_ / floored(m, fl) ** 2, 2.0,
                     "moving target: sup over F3 of R0 = J (grad_x J)^T Phi x / ||grad_q J||^2 "
                     "(x in the frame of eq 3)"),
            Quantity(SPEED, "sup", F3, v0, 1.0,
                     "moving target, speed cap: sup over F3 of V0 = (grad_x J)^T Phi x / "
                     "||grad_q J|| (m/s, x in the frame of eq 3)")]


def ratio_bracket(prepared, R0, T, witness, *, epsilon, power: int = 2) -> tuple[float, float]:
    """``(witness side, sound side)`` of ``sup_F3 R`` from ``sup R0`` and Lemma 4's T
    (``power = 1``: of ``sup V`` from ``sup V0``)."""
    kappa = prepared.workspace.navigation.kappa
    if R0[1] <= 0:
        hi = 0.0 if R0[1] == 0 else R0[1]
    elif not (T < kappa):
        hi = math.inf
    else:
        with mpmath.workprec(113):
            iv = mpmath.iv
            v = iv.mpf(R0[1]) / (1 - iv.mpf(T) / iv.mpf(kappa)) ** power
            hi = math.nextafter(float(mpmath.mpf(v.b)), math.inf)
    at = _R_at if power == 2 else _V_at
    lo = -math.inf if witness is None else at(prepared, witness, epsilon=epsilon)
    return (min(lo, hi), hi)


def law_pieces(prepared, *, epsilon) -> list:
    """``[J, N, ||grad_q J - (J/kappa) grad beta'/beta'||^2, beta']`` on F3 (SymPy): what each
    law's witness side is computed from (the witness search and the checker's arb re-check)."""
    m, ws = prepared.model, prepared.workspace
    kappa = exact(ws.navigation.kappa, "navigation.kappa")
    D = [g - m.J / kappa * b for g, b in zip(m.grad_q_J_engine, m.grad_beta_over_beta,
                                             strict=True)]
    clamp = on_F3(m, epsilon)
    return [m.J, _numerator(prepared), clamp(sp.Add(*(d**2 for d in D))), clamp(m.beta)]


def arb_law_side(law, V, kappa) -> arb | None:
    """``log10 R - log10 c`` of a law in arb from ``V = [J, N, D2, beta']`` (balls at a point),
    None unless ``R``, ``J`` and ``beta'`` are certainly positive."""
    J, N, D2, B = V
    if not (J > 0 and N > 0 and D2 > 0 and B > 0):
        return None
    ln10 = arb(10).log()
    side = (J * N / D2).log() / ln10
    if law == "psi":
        return side
    k = arb(float(kappa))
    ln_D = (J ** k + B).log()  # ln(J^kappa + beta') (arb's exponent range is unbounded)
    ln_c = J.log() - ln_D / k  # ln phi
    if law == "paper":
        ln_c = ln_c + B.log() - ln_D  # ln(1 - w)
    return side - ln_c / ln10


def speed_expression(prepared, *, epsilon):
    """``V = (grad_x J)^T Phi x / ||grad_q J - (J/kappa) grad beta'/beta'||`` on F3."""
    m, ws = prepared.model, prepared.workspace
    kappa = exact(ws.navigation.kappa, "navigation.kappa")
    D = [g - m.J / kappa * b for g, b in zip(m.grad_q_J_engine, m.grad_beta_over_beta,
                                             strict=True)]
    return on_F3(m, epsilon)(_numerator(prepared) / sp.sqrt(sp.Add(*(d**2 for d in D))))


def _V_at(prepared, witness, *, epsilon) -> float:
    """``V`` at a witness, at 60 digits, rounded down by a relative 1e-30."""
    v = speed_expression(prepared, epsilon=epsilon).xreplace(_subs(prepared, witness)).evalf(60)
    return _down(str(v))


def _down(text: str) -> float:
    """The largest double ``<= v - 1e-30 (1 + |v|)`` for a 60-digit decimal ``v`` (laws, issue
    16: read at mpmath's default 53 bits and converted by ``float()``, the value was rounded to
    nearest, which can land above it; the checker's arb re-check of ``sup R``'s witness side
    found one)."""
    with mpmath.workdps(60):
        v = mpmath.mpf(text)
        v = v - mpmath.mpf("1e-30") * (1 + abs(v))
        f = float(v)
        return math.nextafter(f, -math.inf) if mpmath.mpf(f) > v else f


def _subs(prepared, witness) -> dict:
    m, c = prepared.model, prepared.center
    subs = {}
    for i, (qx, qy) in enumerate(witness.q):
        subs[m.q[2 * i]] = sp.Rational(Fraction(qx) - Fraction(float(c[0])))
        subs[m.q[2 * i + 1]] = sp.Rational(Fraction(qy) - Fraction(float(c[1])))
    subs[m.x[0]] = sp.Rational(Fraction(witness.x[0]) - Fraction(float(c[0])))
    subs[m.x[1]] = sp.Rational(Fraction(witness.x[1]) - Fraction(float(c[1])))
    return subs


def _R_at(prepared, witness, *, epsilon) -> float:
    """``R`` at a witness, at 60 digits, rounded down by a relative 1e-30."""
    try:
        v = ratio_expression(prepared, epsilon=epsilon).xreplace(_subs(prepared, witness)).evalf(60)
        return _down(str(v))
    except (TypeError, ValueError):  # issue 17: a branch of eq 51's chord is complex there
        return -math.inf


# ---- log-space bounds of c (mpmath intervals for derive, arb for the re-check) ----------------
def _n_pairs(prepared) -> int:
    return len(prepared.model.pair_keys)


def J_floor(prepared, delta) -> float:
    """A sound lower bound of J on F3: ``delta`` for one robot, where ``F_d = {J < delta}``; 0 for
    a team, whose ``F_d`` (eq 22) also asks every pair to be apart, so that F3 holds points with
    ``J < delta`` (a pair closer than ``d_ij``)."""
    return float(delta) if prepared.model.N == 1 else 0.0


def _log10_c_lower_mp(law, *, delta, epsilon, kappa, sup_J, sup_beta, n_pairs):
    """Sound lower side of ``log10 inf_F3 c`` (mpmath intervals at 113 bits)."""
    if law == "psi":
        return mpmath.iv.mpf(0)
    iv = mpmath.iv
    k = iv.mpf(kappa)
    ln_D = _iv_logaddexp(k * iv.log(iv.mpf(sup_J)), iv.log(iv.mpf(sup_beta)))
    ln_c = iv.log(iv.mpf(delta)) - ln_D / k  # phi >= delta / D^(1/kappa)
    if law == "paper":
        ln_c = ln_c + n_pairs * iv.log(iv.mpf(epsilon)) - ln_D  # 1 - w >= eps^P / D
    return ln_c / iv.log(iv.mpf(10))


def _iv_logaddexp(a, b):
    iv = mpmath.iv
    hi = iv.mpf([max(a.a, b.a), max(a.b, b.b)])
    return hi + iv.log(1 + iv.exp(-abs(a - b)))


def _log10_c_at(prepared, law, witness) -> float:
    """An upper side of ``log10 c(w)`` at the recorded witness (60 digits, widened by 1e-30,
    rounded up to a double)."""
    with mpmath.workdps(60):
        v = _log10_c_mp(prepared, law, witness)
        v = v + mpmath.mpf("1e-30") * (1 + abs(v))
        f = float(v)
        return math.nextafter(f, math.inf) if mpmath.mpf(f) < v else f


def _log10_c_mp(prepared, law, witness):
    """``log10 c(w)`` at 60 digits (an mpf)."""
    if law == "psi":
        return mpmath.mpf(0)
    m, ws = prepared.model, prepared.workspace
    subs = _subs(prepared, witness)
    with mpmath.workdps(60):
        J = mpmath.mpf(str(m.J.xreplace(subs).evalf(60)))
        beta = mpmath.mpf(str(m.beta.xreplace(subs).evalf(60)))
        k = mpmath.mpf(ws.navigation.kappa)
        a, b = k * mpmath.log(J), mpmath.log(beta)
        ln_D = max(a, b) + mpmath.log1p(mpmath.exp(-abs(a - b)))  # ln(J^kappa + beta')
        ln_c = mpmath.log(J) - ln_D / k
        if law == "paper":
            ln_c += mpmath.log(beta) - ln_D
        return ln_c / mpmath.log(10)


def gain_of(ws, law) -> float:
    """``log10 mu`` of a law: the paper's law runs with ``navigation``'s gain, the other two with
    ``simulation.log10_mu`` when set."""
    if law != "paper" and ws.simulation.log10_mu is not None:
        return float(ws.simulation.log10_mu)
    return float(ws.navigation.log10_mu_value)


def law_side(prepared, law, witness, *, epsilon) -> float:
    """``log10 R(w) - log10 c(w)`` at a witness, rounded down (``-inf`` where ``R(w) <= 0``)."""
    if witness is None:
        return -math.inf
    try:
        R = ratio_expression(prepared, epsilon=epsilon).xreplace(_subs(prepared, witness))
        R = str(R.evalf(60))
    except (TypeError, ValueError):  # issue 17: a branch of eq 51's chord is complex there
        return -math.inf
    with mpmath.workdps(60):
        R = mpmath.mpf(R)
        if not R > 0 or not mpmath.isfinite(R):
            return -math.inf
        v = mpmath.log10(R) - _log10_c_mp(prepared, law, witness)
    return _down(mpmath.nstr(v, 60))


def law_point(prepared, law, r0_witness, own, *, epsilon):
    """``(point, witness side)`` of a law: the better of ``sup R0``'s witness and the law's own
    search point (:mod:`.law_witness`, file frame); R0's on a tie, ``(None, -inf)`` without
    either."""
    best = (None, -math.inf)
    for w in (r0_witness, None if own is None else SimpleNamespace(q=own["q"], x=own["x"])):
        v = law_side(prepared, law, w, epsilon=epsilon)
        if w is not None and (best[0] is None or v > best[1]):
            best = (w, v)
    return best


def _log10_mu_min(prepared, law, R, witness, *, delta, epsilon, sup_J,
                  sup_beta, lower=None) -> tuple[float, float]:
    """``log10 mu_min`` of one law: ``(witness side, sound side)`` (``lower``: the witness side
    :func:`law_side` already gave; else from ``R``'s witness side and ``c`` at ``witness``)."""
    ws = prepared.workspace
    if R[1] <= 0:
        return (-math.inf, -math.inf)  # psi never increases: every mu > 0 works
    with mpmath.workprec(113):
        if R[1] == math.inf or (law != "psi" and delta <= 0):
            hi = math.inf  # no finite sup R, or no positive lower bound of phi on F3
        else:
            lc = _log10_c_lower_mp(law, delta=delta, epsilon=epsilon,
                                   kappa=ws.navigation.kappa, sup_J=sup_J, sup_beta=sup_beta,
                                   n_pairs=_n_pairs(prepared))
            v = mpmath.iv.log(mpmath.iv.mpf(R[1])) / mpmath.iv.log(mpmath.iv.mpf(10)) - lc
            hi = float(mpmath.mpf(v.b)) if math.isfinite(float(mpmath.mpf(v.b))) else math.inf
            hi = math.nextafter(hi, math.inf)
        if lower is not None:
            lo = lower
        elif R[0] <= 0 or witness is None:
            lo = -math.inf
        else:
            lr = mpmath.iv.log(mpmath.iv.mpf(R[0])) / mpmath.iv.log(mpmath.iv.mpf(10))
            lo = float(mpmath.mpf(lr.a)) - _log10_c_at(prepared, law, witness)
            lo = math.nextafter(math.nextafter(lo, -math.inf), -math.inf)  # two roundings
    return (lo, hi)


def _T(ctx) -> float:
    """Lemma 4's sound upper side of T (eq 32)."""
    return pair(ctx.conditions["lemma4"].T_eq32)[1]


def law_verdict(log10_mu: float, mu_min: tuple[float, float]) -> str:
    """``mu > mu_min``, decided in log10 (``-inf`` sound side: every gain works)."""
    if mu_min[1] == -math.inf:
        return HOLDS
    return decide((log10_mu, log10_mu), ">", mu_min).verdict


def derive(ctx: Context) -> Derived:
    """Each law's ``log10 mu_min`` bracket and its verdict at the law's gain."""
    prepared = ctx.prepared
    ws = prepared.workspace
    law = ws.simulation.law
    if static(ws):
        model = MODEL(static=True, law=law, laws={}, verdict=HOLDS,
                      note=f"{STATIC_TEXT} (Phi = 0): d psi/dt = -mu c ||grad psi||^2 <= 0 "
                           "for every law, so the moving-target condition holds trivially too")
        return Derived(model, findings(ctx, model))
    c = ws.certification
    own = ctx.own
    unmeetable = None if own is None else own.witness
    witness = ctx.quantities[RATIO].witness
    # issue 16: each law's witness side at the better of R0's witness and its own search
    points = {name: law_point(prepared, name, witness, (getattr(own, "law_points", None)
                                                        or {}).get(name), epsilon=c.epsilon)
              for name in LAWS}
    R = ratio_bracket(prepared, ctx.bracket(RATIO), _T(ctx), points["psi"][0] or witness,
                      epsilon=c.epsilon)
    if unmeetable is not None:
        R = (math.inf, math.inf)  # R -> +inf at the proved critical point
    sup_J, sup_beta = ctx.bracket("sup_J")[1], ctx.bracket("sup_beta")[1]
    ray = None if unmeetable is not None else getattr(own, "law_ray", None)
    unbounded = set(ray["laws"]) if ray is not None else set()  # issue 16: R/c >= c/t
    laws = {}
    for name in LAWS:
        w, lo = points[name]
        mm = (math.inf, math.inf) if unmeetable is not None or name in unbounded else _log10_mu_min(
            prepared, name, R, w, delta=J_floor(prepared, c.delta), epsilon=c.epsilon,
            sup_J=sup_J, sup_beta=sup_beta, lower=lo)
        if mm[0] > mm[1]:
            raise CanavError(f"internal error: moving_target: the {name} law's witness side "
                             f"{mm[0]!r} lies above its sound side {mm[1]!r}")
        g = gain_of(ws, name)
        laws[name] = LawGainModel(
            law=name, c=LAW_C[name], log10_mu=g, verdict=law_verdict(g, mm),
            log10_mu_min=DerivedModel(
                lower=num(mm[0]), upper=num(mm[1]),
                formula="log10 sup_F3 R - log10 inf_F3 c (sound); log10 R(w) - log10 c(w) at "
                        "the law's witness w (the better of sup R0's witness and the law's "
                        "own search)", inputs=[RATIO, "sup_J", "sup_beta"]),
            witness=None if w is None or not math.isfinite(mm[0]) else WitnessModel(
                q=[list(v) for v in w.q], x=list(w.x)))
    V = (math.inf, math.inf) if unmeetable is not None else ratio_bracket(
        prepared, ctx.bracket(SPEED), _T(ctx), ctx.quantities[SPEED].witness,
        epsilon=c.epsilon, power=1)
    cap = speed_cap(ws, V)
    model = MODEL(static=False, law=law, laws=laws,
                  verdict=law_and_cap(laws[law].verdict, cap),
                  sup_R=DerivedModel(lower=num(R[0]), upper=num(R[1]), inputs=[RATIO, "lemma4"],
                                     formula="max(0, sup R0) / (1 - T/kappa)^2 (sound); R(w) "
                                             "at the psi law's witness w"),
                  note="d psi/dt < 0 on F3 while the target is in the region (x_dot = Phi x), "
                       "for the uncapped law (with a speed cap: only where the cap does not "
                       "bind); a statement about where the Lyapunov function decreases, not a "
                       "convergence theorem",
                  unmeetable=unmeetable, nf_saddle=_nf_saddle(own), speed_cap=cap,
                  off_saddle=_off_saddle(ctx, own, sup_J=sup_J, sup_beta=sup_beta),
                  critical_evidence=None if own is None or unmeetable is not None
                  else own.evidence, law_ray=ray)
    return Derived(model, findings(ctx, model))


def speed_cap(ws, V) -> dict:
    """The speed-cap condition ``v_max > sup V`` (see the module) of the simulated law."""
    v_max = ws.simulation.v_max
    applies = v_max is not None and ws.simulation.law != "paper"
    verdict = decide((float(v_max),) * 2, ">", V).verdict if v_max is not None else None
    if applies:
        text = (f"the {ws.simulation.law} law is capped at v_max = {v_max:g} m/s: psi also "
                f"decreases where the cap binds iff v_max > sup V, sup V in "
                f"[{V[0]:.4g}, {V[1]:.4g}] m/s: {verdict}")
    else:
        text = ("no speed cap on the simulated law; a cap v_max would keep d psi/dt < 0 where "
                f"it binds iff v_max > sup V, sup V in [{V[0]:.4g}, {V[1]:.4g}] m/s")
    return {"v_max": v_max, "applies": applies, "sup_V": {"lower": num(V[0]), "upper": num(V[1])},
            "verdict": verdict, "text": text}


def law_and_cap(law_verdict_: str, cap: dict) -> str:
    """The condition's verdict: the law's, and the cap's when the simulated law is capped."""
    return combine([law_verdict_, cap["verdict"]]) if cap["applies"] else law_verdict_


def _nf_saddle(own) -> dict | None:
    """The navigation record's saddle boxes with the statement the report shows."""
    sad = None if own is None else own.saddle
    if sad is None:
        return None
    und = sad.get("undecided_boxes", 0)
    if und:
        text = (f"the navigation certificate is not complete: {und} boxes are undecided "
                f"(volume {sad.get('undecided_volume', math.nan):.4g}) and {sad['boxes']} "
                "closed with its saddle claim; critical points of psi may lie in either, so "
                "no part of F3 is known free of them. This is a statement about where the "
                "Lyapunov function decreases, not a convergence theorem")
    elif sad["boxes"] == 0:
        text = ("the navigation certificate needed no saddle claim: every critical point of psi "
                "with J >= delta was excluded by its no-critical-point claims")
    else:
        text = (f"the navigation certificate needed its saddle claim on {sad['boxes']} boxes "
                f"(total volume {sad['volume']:.4g} over (q, x), {sad['fraction']:.3g} of its "
                "root box; by nearest numerical critical point in groups): the critical points "
                "of psi with J >= delta lie there. On F3 minus "
                "these boxes grad psi != 0; the moving-target bound is certified over all of F3"
                + (", and separately over F3 minus these boxes (off_saddle)" if getattr(
                    own, "off_saddle", None) else " (its sup over F3 minus the boxes is not "
                    "computed)") + ". This is a statement about "
                "where the Lyapunov function decreases, not a convergence theorem")
    return {**sad, "statement": text}


OFF_SADDLE_KEY = "moving_target_off_saddle"
"""The off-saddle record's name in the certificate's ``proof`` section."""
OFF_SADDLE_TEXT = (
    "psi decreases (d psi/dt < 0, x_dot = Phi x) at every point of {region} while the target "
    "is in its region, for mu above the law's log10 mu_min here. This is a statement about "
    "where the Lyapunov function decreases, not a convergence theorem; it is reported beside "
    "the condition on all of F3 and does not make the deployment certified where that one "
    "fails")


def _file_point(prepared, p):
    """A model-frame point ``(q, x)`` as the witness shape of :func:`_subs` (file frame)."""
    c = np.asarray(prepared.center, dtype=float)
    n = p.size - 2
    q = [(float(p[2 * i] + c[0]), float(p[2 * i + 1] + c[1])) for i in range(n // 2)]
    return SimpleNamespace(q=q, x=(float(p[n] + c[0]), float(p[n + 1] + c[1])))


def _off_saddle(ctx, own, *, sup_J, sup_beta) -> dict | None:
    """The condition on F3 minus the navigation record's saddle and undecided leaves
    (issue 18, item 2; :mod:`.moving_off_saddle`): ``sup R`` and each law's ``log10 mu_min``
    there, with the excluded boxes. Reported only: the condition's verdict stays the one on
    all of F3."""
    off = None if own is None else getattr(own, "off_saddle", None)
    if off is None:
        return None
    prepared, c = ctx.prepared, ctx.prepared.workspace.certification
    summ, point = off["summary"], off["witness"]
    w = None if point is None else _file_point(prepared, point)
    lo = -math.inf if w is None else _R_at(prepared, w, epsilon=c.epsilon)
    R = (min(lo, summ["sup_R_upper"]), summ["sup_R_upper"])
    laws = {}
    for name in LAWS:
        mm = _log10_mu_min(prepared, name, R, w, delta=J_floor(prepared, c.delta),
                           epsilon=c.epsilon, sup_J=sup_J, sup_beta=sup_beta)
        laws[name] = {"log10_mu_min": {"lower": num(mm[0]), "upper": num(mm[1])},
                      "holds_at_gain": law_verdict(gain_of(prepared.workspace, name), mm)}
    sad = getattr(own, "saddle", None) or {}
    region = (f"F3 minus the navigation record's {sad.get('boxes', 0)} saddle boxes (volume "
              f"{sad.get('volume', 0.0):.4g} over (q, x))")
    if sad.get("undecided_boxes"):
        region += (f" and its {sad['undecided_boxes']} undecided boxes (volume "
                   f"{sad.get('undecided_volume', math.nan):.4g}: critical points of psi may lie "
                   "there too)")
    if prepared.model.N > 1:
        region += (" and minus the points of F3 with J < delta (outside the navigation "
                   "record's region)")
    return {"region": region,
            "sup_R": {"lower": num(R[0]), "upper": num(R[1]),
                      "formula": "max over the no-critical-point leaves (and their bisections) "
                                 "meeting F3 of kappa^2 sup (J N)_+ / (lower side of ||F||)^2 "
                                 "(sound); R at the best sampled point (witness)"},
            "laws": laws,
            "excluded": {k: sad.get(k) for k in ("boxes", "volume", "fraction", "bounding_box",
                                                  "undecided_boxes", "undecided_volume")},
            "boxes": summ["boxes"], "boxes_meeting_F3": summ["boxes_meeting_F3"],
            "leaves": summ["leaves"], "refined_leaves": summ["refined_leaves"],
            **({"near_leaves": summ["near_leaves"]} if "near_leaves" in summ else {}),  # split
            "converged": summ["converged"], "gap_target": summ["gap_target"],
            "seconds": summ["seconds"],
            "witness": None if w is None else {"q": [list(v) for v in w.q], "x": list(w.x)},
            "record": OFF_SADDLE_KEY,
            "statement": OFF_SADDLE_TEXT.format(region=region)}


def findings(ctx, model) -> tuple:
    """Static target: holds trivially. Moving: no gain works at a proved critical point of psi
    (``unmeetable``), or, for a team without that proof, the numerical evidence; a gain no robot
    has (the paper's law's ``mu_min`` beyond ``10^12``, witness side)."""
    if model.static:
        return (FindingModel(kind="static-target", text=f"{STATIC_TEXT}: Phi = 0, so "
                             "d psi/dt = -mu c ||grad psi||^2 <= 0 for every law and every "
                             "mu > 0", witness=None, quantities=[]),)
    w = model.unmeetable
    if w is not None:
        f = w["file"]
        pts = ", ".join(f"({p[0]:.6g}, {p[1]:.6g})" for p in f["q"])
        return (FindingModel(
            kind="moving-target-unmeetable",
            text=f"no gain works: F3 holds a critical point of psi(., x) (proved: Krawczyk's "
                 f"test, a unique zero of grad psi in a box of half-width "
                 f"{_half_width(w):.2g} m around q = {pts}, x = ({f['x'][0]:.6g}, "
                 f"{f['x'][1]:.6g}), Morse index {w.get('index')} numerically) where "
                 f"(grad_x J)^T Phi x / J >= {w['psi_dot_lower']:.4g} 1/s > 0; there u = 0 for "
                 f"every law, so d psi/dt > 0 whatever mu: log10 mu_min = +inf for the psi, "
                 f"scheduled and paper laws",
            witness={"q": f["q"], "x": f["x"]}, quantities=[]),)
    out = ()
    if pair(model.sup_R)[1] == math.inf:
        out += (FindingModel(kind="moving-target-unmeetable-unproved",
                             text=_unproved_text(model.critical_evidence), witness=None,
                             quantities=[RATIO]),)
    if model.law_ray is not None:
        out += (_law_ray_finding(model.law_ray),)
    p = model.laws["paper"]
    lo = pair(p.log10_mu_min)[0]
    if lo <= UNREALISTIC_LOG10_MU or lo == math.inf:
        return out
    psi_hi = pair(model.laws["psi"].log10_mu_min)[1]
    psi = f"; the psi law needs log10 mu > {psi_hi:.4g} (sound side)" if math.isfinite(
        psi_hi) else ""
    return out + (FindingModel(
        kind="gain-unrealistic",
        text=f"the paper's law u = -mu grad phi needs log10 mu >= {lo:.6g} for phi (and psi) "
             f"to decrease at a point of F3 (witness): grad phi = phi (1 - w) grad psi, and "
             f"1 - w = beta'/(J^kappa + beta') is astronomically small away from the goal{psi}",
        witness=p.witness or ctx.quantities[RATIO].witness, quantities=[RATIO]),)


def _law_ray_finding(ray) -> FindingModel:
    """issue 16: the laws whose required gain is proved unbounded on F3."""
    names = " and ".join(ray["laws"])
    return FindingModel(
        kind="moving-target-law-unbounded",
        text=f"no gain works for the {names} law(s) (proved): along a ray from two robots on the "
             f"sensing ring exactly d_ij apart (J = 0, grad J = 0 there, in F_d) into F3 (the pair "
             f"d_ij - 2 sigma t apart), R / c >= {ray['c_lower']:.4g} / t for every t in (0, "
             f"{float.fromhex(ray['t0']):.3g}] (exponent 1): c = phi -> 0 faster than R, so for "
             "every mu, d psi/dt > 0 at the ray's points with t < c_lower / mu (log10 mu_min = "
             "+inf; moving_target.law_ray, re-proved by the checker)", witness=None, quantities=[RATIO])


def _unproved_text(ev) -> str:
    """Inconclusive, with the numerical evidence (never a claim)."""
    head = ("inconclusive: the sound side of sup R is +inf (Lemma 4's T is not below kappa: "
            "F3 may hold critical points of psi, where u = 0 for every law and d psi/dt = "
            "(grad_x J)^T Phi x / J whatever mu); ")
    if not ev or not ev.get("candidates"):
        return head + "no numerical critical point of psi is known here"
    n, f3, away = ev["candidates"], ev["in_F3"], ev["moving_away"]
    if away:
        return head + (f"{away} of the navigation record's {n} numerical critical point(s) "
                       f"lie in F3 with (grad_x J)^T Phi x > 0 (largest d psi/dt "
                       f"{ev['largest_psi_dot']:.3g} 1/s, floats), where no gain would work, "
                       f"but none was proved ({ev['tried']} tried)")
    if f3:
        return head + (f"at the {f3} numerical critical point(s) of psi in F3 (of {n}) the "
                       f"target's motion makes psi decrease (largest d psi/dt "
                       f"{ev['largest_psi_dot']:.3g} 1/s < 0, floats): they do not refute the "
                       "condition, and no finite gain is proved")
    return head + f"none of the {n} numerical critical point(s) of psi lies in F3"


def _half_width(w) -> float:
    return max(float.fromhex(b) - float.fromhex(a) for a, b in zip(
        w["q_lo"], w["q_hi"], strict=True)) / 2


def _n_critical(ctx) -> int:
    nav = ctx.conditions.get("navigation")
    return len(getattr(nav, "critical_points", None) or [])


def _arb_log10(v: float) -> arb:
    return arb(v).log() / arb(10).log()


def _arb_log10_c_lower(law, *, delta, epsilon, kappa, sup_J, sup_beta, n_pairs) -> arb:
    if law == "psi":
        return arb(0)
    k = arb(kappa)
    a, b = k * arb(sup_J).log(), arb(sup_beta).log()
    big = a if a > b else b if b > a else a.union(b)
    ln_D = big + (1 + (-abs(a - b)).exp()).log()  # ln((sup J)^kappa + sup beta')
    ln_c = arb(delta).log() - ln_D / k
    if law == "paper":
        ln_c = ln_c + n_pairs * arb(epsilon).log() - ln_D
    return ln_c / arb(10).log()


def recheck(ctx, model) -> list[Check]:
    """Each law's sound side re-derived in arb from the re-proved ``sup R``; verdicts re-decided."""
    ws = ctx.prepared.workspace
    out = [Check("moving_target:static", model.static == static(ws),
                 f"recorded static={model.static}")]
    if model.static:
        return out + [Check("moving_target:verdict", model.verdict == HOLDS, model.verdict)]
    c = ws.certification
    if model.unmeetable is not None:
        return out + _recheck_unmeetable(ctx, model) + _recheck_off_saddle(ctx, model)
    R0, T, kappa = ctx.bracket(RATIO), _T(ctx), ws.navigation.kappa
    R = pair(model.sup_R)
    if R0[1] <= 0:
        ok_R = R[1] >= R0[1]
    elif not (T < kappa):
        ok_R = R[1] == math.inf
    else:
        with A._Prec():
            ok_R = A.hi_ok(R[1], arb(R0[1]) / (1 - arb(T) / arb(kappa)) ** 2)
    out.append(Check("moving_target:sup_R", ok_R, f"recorded sound side {R[1]!r}"))
    out += _recheck_witness_sides(ctx, model)
    sJ, sb = ctx.bracket("sup_J")[1], ctx.bracket("sup_beta")[1]
    unbounded = _recheck_law_ray(ctx, model, out)
    for name in LAWS:
        rec = model.laws.get(name)
        if rec is None:
            out.append(Check(f"moving_target:{name}", False, "missing"))
            continue
        lo, hi = pair(rec.log10_mu_min)
        if lo == math.inf:  # +inf on the witness side needs a proof: the law's ray
            ok = hi == math.inf and name in unbounded
        elif R[1] <= 0:
            ok = hi == -math.inf
        elif hi == math.inf:
            ok = True
        elif R[1] == math.inf or not (sJ < math.inf and sb < math.inf) or (
                name != "psi" and J_floor(ctx.prepared, c.delta) <= 0):
            ok = False
        else:
            with A._Prec():
                rig = _arb_log10(R[1]) - _arb_log10_c_lower(
                    name, delta=J_floor(ctx.prepared, c.delta), epsilon=c.epsilon,
                    kappa=ws.navigation.kappa,
                    sup_J=sJ, sup_beta=sb, n_pairs=len(ctx.prepared.model.pair_keys))
                ok = A.hi_ok(hi, rig)
        v = law_verdict(gain_of(ws, name), (lo, hi))
        out.append(Check(f"moving_target:{name}", ok and v == rec.verdict
                         and rec.log10_mu == gain_of(ws, name),
                         f"recorded log10 mu_min {(lo, hi)}, verdict {rec.verdict} (re-derived "
                         f"{v})"))
    out += _recheck_cap(ctx, model, T, kappa)
    return out + _recheck_off_saddle(ctx, model)


def _recheck_law_ray(ctx, model, out) -> set:
    """issue 16: the laws whose unbounded gain the checker re-proves
    (``ctx.tools.recheck_law_ray``); appends the check when a ray is recorded."""
    ray = model.law_ray
    if ray is None:
        return set()
    tool = getattr(ctx.tools, "recheck_law_ray", None)
    why = "no checker tools to re-prove it" if tool is None else tool(ray)
    out.append(Check("moving_target:law_ray", not why, why or "R / c >= c_lower / t on the "
                     "recorded ray re-proved in arb (no gain works for "
                     f"{', '.join(map(str, ray.get('laws', [])))})"))
    return set() if why else set(ray["laws"])


def _recheck_witness_sides(ctx, model) -> list[Check]:
    """issue 16: each law's witness side of ``log10 mu_min`` and ``sup R``'s re-derived in
    arb at the law's recorded point (R0's witness when none is recorded), which must be
    certainly in F3 (``ctx.tools.moving_law_pieces``)."""
    r0 = ctx.quantities[RATIO].witness
    tool = getattr(ctx.tools, "moving_law_pieces", None)
    kappa = ctx.prepared.workspace.navigation.kappa
    out = []

    def side(law, w):
        V = None if w is None or tool is None else tool(w)
        if V is None:
            return None
        with A._Prec():
            return arb_law_side(law, V, kappa)

    for name in LAWS:
        rec = model.laws.get(name)
        if rec is None:
            continue
        lo = pair(rec.log10_mu_min)[0]
        if lo in (-math.inf, math.inf):  # nothing claimed, or the critical point's +inf
            continue
        s = side(name, rec.witness or r0)
        out.append(Check(f"moving_target:{name}:witness", A.lo_ok(lo, s), f"witness side "
                         f"{lo!r} re-derived in arb at a point certainly in F3" if A.lo_ok(
                             lo, s) else f"witness side {lo!r} not re-derived in arb (re-derived "
                         f"{s}; the point must be certainly in F3 with R > 0)"))
    R_lo = pair(model.sup_R)[0]
    if math.isfinite(R_lo) and R_lo > 0:
        psi = model.laws.get("psi")
        s = side("psi", (psi.witness if psi is not None else None) or r0)
        with A._Prec():
            ok = s is not None and A.lo_ok(R_lo, arb(10) ** s)
        out.append(Check("moving_target:sup_R:witness", ok, f"sup R's witness side {R_lo!r} "
                         + ("re-derived in arb" if ok else "not re-derived in arb")))
    V_lo = unnum(((model.speed_cap or {}).get("sup_V") or {}).get("lower", "-inf"))
    if math.isfinite(V_lo):  # V = N / ||D|| at sup V0's witness (a cap's "fails" reads it)
        w = ctx.quantities[SPEED].witness
        V = None if w is None or tool is None else tool(w)
        with A._Prec():
            ok = V is not None and bool(V[2] > 0) and A.lo_ok(V_lo, V[1] / V[2].sqrt())
        out.append(Check("moving_target:sup_V:witness", ok, f"sup V's witness side {V_lo!r} "
                         + ("re-derived in arb" if ok else "not re-derived in arb at a point "
                            "certainly in F3")))
    return out


def _law_hi_ok(ctx, name, R_hi, hi) -> bool:
    """A law's recorded sound side of ``log10 mu_min`` re-derived in arb from ``sup R <=
    R_hi``."""
    ws, c = ctx.prepared.workspace, ctx.prepared.workspace.certification
    if R_hi <= 0:
        return hi == -math.inf
    if hi == math.inf:
        return True
    sJ, sb = ctx.bracket("sup_J")[1], ctx.bracket("sup_beta")[1]
    if R_hi == math.inf or not (sJ < math.inf and sb < math.inf) or (
            name != "psi" and J_floor(ctx.prepared, c.delta) <= 0):
        return False
    with A._Prec():
        rig = _arb_log10(R_hi) - _arb_log10_c_lower(
            name, delta=J_floor(ctx.prepared, c.delta), epsilon=c.epsilon,
            kappa=ws.navigation.kappa, sup_J=sJ, sup_beta=sb,
            n_pairs=len(ctx.prepared.model.pair_keys))
        return A.hi_ok(hi, rig)


def _recheck_off_saddle(ctx, model) -> list[Check]:
    """The condition on F3 minus NF's saddle boxes (:mod:`canav_verify.checker.
    moving_off_saddle_replay` re-proves its record; it relies on the navigation record's
    re-check); each law's sound side re-derived in arb from the record's ``sup R``."""
    off = model.off_saddle
    if off is None:
        return []
    if is_noise(ctx.prepared):  # eq 51's J is not C1: the mean-value form does not apply
        return [Check("moving_target:off_saddle", False, "not applicable to eq 51 (J is not "
                      "C1), yet recorded")]
    proof = (ctx.proof or {}).get(OFF_SADDLE_KEY)
    nav = (ctx.proof or {}).get("navigation")
    if proof is None or nav is None or ctx.tools is None or not hasattr(
            ctx.tools, "recheck_moving_off_saddle"):
        return [Check("moving_target:off_saddle", False, "no record or no checker tools")]
    g = float(proof.get("grad_floor", math.inf))
    ok_g = g <= 0 or g <= ctx.bracket("inf_grad_J")[0]
    why = ctx.tools.recheck_moving_off_saddle(proof, nav, grad_floor=g) if ok_g else \
        f"its floor of ||grad J|| {g!r} is above the proved inf_grad_J"
    R_hi = unnum(off["sup_R"]["upper"])
    out = [Check("moving_target:off_saddle", not why and R_hi >= float(proof["sup_R_upper"]),
                 why or f"sup R over F3 minus the saddle boxes <= {R_hi!r} re-proved")]
    for name in LAWS:
        rec = (off.get("laws") or {}).get(name)
        if rec is None:
            out.append(Check(f"moving_target:off_saddle:{name}", False, "missing"))
            continue
        lo, hi = unnum(rec["log10_mu_min"]["lower"]), unnum(rec["log10_mu_min"]["upper"])
        if not lo <= hi:  # a malformed bracket is a failed check, not an error
            out.append(Check(f"moving_target:off_saddle:{name}", False,
                             f"recorded log10 mu_min {(lo, hi)}: lower above upper"))
            continue
        v = law_verdict(gain_of(ctx.prepared.workspace, name), (lo, hi))
        out.append(Check(f"moving_target:off_saddle:{name}", lo < math.inf and _law_hi_ok(
            ctx, name, R_hi, hi) and rec.get("holds_at_gain") == v,
            f"recorded log10 mu_min {(lo, hi)} off the saddle boxes"))
    return out


def _recheck_cap(ctx, model, T, kappa) -> list[Check]:
    """``sup V``'s sound side re-derived in arb, the cap's verdict and the condition's."""
    ws = ctx.prepared.workspace
    cap = model.speed_cap
    if cap is None:
        return [Check("moving_target:speed_cap", False, "missing")]
    V0 = ctx.bracket(SPEED)
    V = (float(cap["sup_V"]["lower"]), float(cap["sup_V"]["upper"]))
    if V0[1] <= 0:
        ok = V[1] >= V0[1]
    elif not (T < kappa):
        ok = V[1] == math.inf
    else:
        with A._Prec():
            ok = A.hi_ok(V[1], arb(V0[1]) / (1 - arb(T) / arb(kappa)))
    want = speed_cap(ws, V)
    ok = ok and all(cap.get(k) == want[k] for k in ("v_max", "applies", "verdict"))
    return [Check("moving_target:speed_cap", ok, f"recorded sup V sound side {V[1]!r}, "
                  f"verdict {cap.get('verdict')}"),
            Check("moving_target:verdict", model.law == ws.simulation.law and model.verdict
                  == law_and_cap(model.laws[model.law].verdict, cap), model.verdict)]


def _recheck_unmeetable(ctx, model) -> list[Check]:
    """The critical point re-proved in arb by the checker; every law ``[+inf, +inf]``, fails."""
    ws = ctx.prepared.workspace
    if ctx.tools is None or not hasattr(ctx.tools, "recheck_moving_witness"):
        return [Check("moving_target:unmeetable", False, "no checker tools to re-prove it")]
    why = ctx.tools.recheck_moving_witness(model.unmeetable)
    out = [Check("moving_target:unmeetable", not why, why or "critical point of psi in F3 "
                 "with d psi/dt > 0 re-proved in arb")]
    for name in LAWS:
        rec = model.laws.get(name)
        ok = rec is not None and pair(rec.log10_mu_min) == (math.inf, math.inf) and (
            rec.verdict == FAILS) and rec.log10_mu == gain_of(ws, name)
        out.append(Check(f"moving_target:{name}", ok, "log10 mu_min [+inf, +inf], fails"))
    out.append(Check("moving_target:sup_R", model.sup_R is not None
                     and pair(model.sup_R) == (math.inf, math.inf), "sup R [+inf, +inf]"))
    cap = model.speed_cap or {}
    out.append(Check("moving_target:speed_cap", (cap.get("sup_V") or {}).get("lower") == "inf"
                     and cap["sup_V"].get("upper") == "inf", "sup V [+inf, +inf]"))
    out.append(Check("moving_target:verdict", model.verdict == FAILS
                     and model.law == ws.simulation.law, model.verdict))
    return out


def advice(model, quantities, fmt, *, n_robots: int, epsilon: float) -> Advice:
    """What gain the simulated law needs for psi to decrease on F3."""
    if model.static:
        return Advice(TITLE, "d ψ/dt < 0 on F3", "", None, "", 0.0,
                      f"{STATIC_TEXT} (every law, every μ > 0)")
    rec = model.laws[model.law]
    lo, hi = pair(rec.log10_mu_min)
    ray_laws = (model.law_ray or {}).get("laws", [])
    others = ", ".join(f"{n}: log10 μ > {fmt.up(pair(r.log10_mu_min)[1])}"
                       if math.isfinite(pair(r.log10_mu_min)[1])  # report (issue 19): no "> inf"
                       else f"{n}: no gain works" if n in ray_laws
                       else f"{n}: no finite gain proved" for n, r in model.laws.items())
    if model.unmeetable is not None:
        hint = ("no gain works: F3 holds a proved critical point of ψ where the target moves "
                "away (d ψ/dt > 0 for every μ and every law)")
    elif model.law_ray is not None and model.law in model.law_ray["laws"]:
        hint = (f"no gain works for the {model.law} law: R / c >= "
                f"{model.law_ray['c_lower']:.4g} / t along a proved ray into F3 ({others})")
    elif rec.verdict == HOLDS:
        hint = f"holds for the {model.law} law ({others})"
    elif hi == math.inf:
        hint = (f"no finite gain is proved for the {model.law} law: the sound side of sup R is "
                f"+inf (F3 may hold a critical point of ψ); {others}")
    elif rec.verdict == FAILS:
        hint = f"log10 μ > {fmt.up(hi)} would hold for the {model.law} law ({others})"
    else:
        hint = f"inconclusive: log10 μ > {fmt.up(hi)} would hold ({others})"
    cap = model.speed_cap or {}
    if cap.get("applies"):
        hint += (f"; speed cap {cap['v_max']:g} m/s: needs v_max > sup V ≤ "
                 f"{fmt.up(float(cap['sup_V']['upper']))} m/s ({cap['verdict']})")
    return Advice(TITLE, f"μ > sup R / c ({model.law} law)", "log10 μ_min", (lo, hi),
                  "log10 μ", rec.log10_mu, hint)
