"""The communication-noise receiver's goal set, and which of the paper's lemmas apply (eq 51).

For the packet-dropping receiver ``min J = 0`` and the goal set is ``F_d(delta) = {0 <= J <
delta}`` (eq 22). For the communication-noise receiver ``J = sum_j f(q_j) + sum g_ij`` with
``f = alpha (||q - x|| - r_s)^2 + sigma^2(SNR(q))`` (eq 51) and ``sigma^2 > 0`` everywhere (the
bit error rate ``erfc(sqrt(gamma))/2`` is positive), so ``inf J > 0``: f's minimisers sit where
tracking and link quality balance. The tracking set is therefore

    F_d^noise(delta) = {J < inf J + delta, ||q_i - q_j|| >= d_ij for every robot pair},

and every condition is stated with ``ell``, the *sound lower side* of ``inf J`` over ``F'``
(x over the target region), in place of ``inf J``: ``{J < ell + delta}`` is a subset of the
tracking set, so ``F3 = F' - (F_d u F0 u F1 u F2 u dF')`` computed with it is a superset of the
true one and every sup / inf over it stays sound. :func:`inf_J_spec` is the quantity,
:func:`cond_tracking` and :func:`cond_F3_noise` the sets (the reduced form of
:func:`canav_verify.certificates.paper_regions.cond_F3`).

:func:`lemma_applicability` is the re-derivation of which of the paper's results carry over (the
paper states none for this receiver: "see [8]"). Two facts drive it:

* ``phi``'s critical points solve ``kappa beta' grad J = J grad beta'`` (eq 28). With ``J > 0``
  at a minimiser of ``J`` the right side is not 0 unless ``grad beta' = 0``: the minima of
  ``phi`` are displaced from those of ``J`` (by ``O(1/kappa)``), so Lemma 2 (``J = 0`` at the
  goal) does not carry over, while Lemma 3 holds more easily (``J > 0`` on ``dF'`` always).
* The deterministic SNR is continuous but not differentiable everywhere: the path loss has a
  kink on the circle ``||q - q_b|| = d_0`` (``near_field_m``), and the shadowing term
  ``-a_k chord_k(q)`` has an *unbounded* gradient on the two rays from the base station tangent
  to every obstacle with ``a_k > 0`` (the chord grows like the square root of the distance into
  the shadow). So ``J`` is not ``C^1`` there, ``sup ||grad J||`` and ``||hess J||`` are infinite
  near those rays, and the curvature arguments (Lemma 5, the navigation-function certificate)
  cannot hold on them; numerically the effect is scaled by ``erfc'(sqrt(gamma))``, which is far
  below double range at high SNR.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from canav_verify.errors import ArgumentError
from canav_verify.symbolic.spec import exact
from canav_verify.workspace import Workspace

__all__ = [
    "APPLIES",
    "APPLIES_MODIFIED",
    "L_bracket_noise",
    "DOES_NOT_APPLY",
    "LemmaApplicability",
    "cond_F3_noise",
    "cond_tracking",
    "lemma_applicability",
    "nonsmooth_features",
]

APPLIES = "applies"
APPLIES_MODIFIED = "applies-modified"
DOES_NOT_APPLY = "does-not-apply"


def _exact(value, name):
    return exact(value, name)


def _dn(v: float) -> float:
    return math.nextafter(v, -math.inf)


def _up(v: float) -> float:
    return math.nextafter(v, math.inf)


def L_bracket_noise(inf_h: tuple[float, float], sup_A_norm2: tuple[float, float]):
    """Bracket of Lemma 1's ``L(delta) = sqrt(sup ||A||^2) / (3 sqrt(inf h))`` for eq 51.

    The proof of Lemma 1 gives ``grad J != 0`` once ``3 nu sqrt(h) > ||A||``; eq 19 is that
    bound with eq 17's ``sup ||A||^2 = 4N(2R - r_s)^2``, which holds for eq 14 only. Each IEEE
    operation is rounded one ulp outward; the upper side uses the sound sides (``inf h``'s
    lower, ``sup ||A||^2``'s upper), the lower side the witness sides.

    Parameters
    ----------
    inf_h : (float, float)
        Bracket of ``inf h(delta)``.
    sup_A_norm2 : (float, float)
        Bracket of ``sup ||grad_q sum_j f(q_j)||^2`` over E (:func:`sup_A_norm2_spec`).

    Returns
    -------
    (float, float)
    """
    (h_lo, h_hi), (a_lo, a_hi) = (tuple(map(float, inf_h)), tuple(map(float, sup_A_norm2)))
    if h_lo <= 0 or not math.isfinite(a_hi):
        hi = math.inf
    else:
        hi = _up(_up(math.sqrt(a_hi)) / _dn(3.0 * _dn(math.sqrt(h_lo))))
    if not math.isfinite(h_hi) or a_lo <= 0:
        lo = 0.0
    else:
        lo = max(0.0, _dn(_dn(math.sqrt(a_lo)) / _up(3.0 * _up(math.sqrt(h_hi)))))
    return lo, hi


def cond_tracking(model, inf_J_lower, delta):
    """The tracking set ``J < ell + delta`` with every robot pair at least ``d_ij`` apart.

    ``ell`` is the sound lower side of ``inf J`` (``<= inf J``), so the set is contained in
    ``{J < inf J + delta}``; with ``ell = 0`` it is eq 22's ``F_d(delta)`` (``J >= 0`` always).

    Parameters
    ----------
    model : Model
    inf_J_lower : float
        Sound lower side of ``inf J`` (finite; ``-inf`` is not a usable goal set).
    delta : float or sympy.Rational
    """
    if not math.isfinite(float(inf_J_lower)):
        raise ArgumentError(f"inf_J_lower: must be finite, got {inf_J_lower!r}")
    level = sp.Rational(float(inf_J_lower)) + _exact(delta, "delta")  # the exact double
    apart = [sp.sqrt(sum((a - b) ** 2 for a, b in zip(model.robot(i), model.robot(j),
                                                         strict=True))) >= model.spec.d[(i, j)]
             for i, j in model.robot_pairs]
    return sp.And(model.J < level, *apart)


def cond_F3_noise(model, inf_J_lower, delta, epsilon):
    """``F3`` (eq 26, reduced form) with the tracking set in place of ``F_d``:
    ``not tracking`` and ``beta'_ij >= epsilon`` for every pair."""
    eps = _exact(epsilon, "epsilon")
    return sp.And(sp.Not(cond_tracking(model, inf_J_lower, delta)),
                  *(b >= eps for b in model.beta_terms.values()))


@dataclass(frozen=True)
class LemmaApplicability:
    """Whether one of the paper's results carries over to the communication-noise receiver.

    Attributes
    ----------
    name : str
        ``lemma1`` ... ``lemma6``, ``validity`` or ``navigation``.
    status : {"applies", "applies-modified", "does-not-apply"}
    reason : str
        One paragraph, in the paper's terms.
    """

    name: str
    status: str
    reason: str


def nonsmooth_features(ws: Workspace) -> dict:
    """Where this workspace's deterministic SNR (and so eq 51's ``J``) is not ``C^1``.

    Returns
    -------
    dict
        ``shadow_rays``: the obstacles (indices) with ``attenuation_db_per_m > 0``, each with two
        tangent rays from the base station where ``||grad J||`` is unbounded;
        ``near_field_kink``: whether the circle ``||q - q_b|| = near_field_m`` reaches the
        workspace (a kink of the path loss).
    """
    shadows = tuple(k for k, o in enumerate(ws.obstacles) if o.attenuation_db_per_m > 0)
    b = ws.base_station.position
    c = ws.workspace.center
    d0 = ws.channel.path_loss.near_field_m
    gap = math.hypot(b[0] - c[0], b[1] - c[1])
    kink = gap - d0 < ws.workspace.radius and gap + d0 > 0
    return {"shadow_rays": shadows, "near_field_kink": bool(kink)}


def lemma_applicability(ws: Workspace) -> tuple[LemmaApplicability, ...]:
    """Which of the paper's lemmas apply to this workspace's communication-noise receiver.

    Parameters
    ----------
    ws : Workspace
        With ``channel.receiver = "communication-noise"`` (for another receiver every lemma
        applies as printed and this returns an empty tuple).

    Returns
    -------
    tuple of LemmaApplicability
        One entry per result: ``lemma1`` ... ``lemma6``, ``validity``, ``navigation``.
    """
    if not (ws.channel.enabled and ws.channel.receiver == "communication-noise"):
        return ()
    feat = nonsmooth_features(ws)
    shadows = feat["shadow_rays"]
    where = []
    if shadows:
        where.append(f"on the tangent rays from the base station to obstacles {list(shadows)} "
                     "(attenuation > 0), where ||grad J|| is unbounded")
    if feat["near_field_kink"]:
        where.append("on the circle ||q_j - q_b|| = near_field_m (a kink of the path loss)")
    smooth = not where
    nonsmooth = "J is not C^1 " + " and ".join(where) if where else "J is smooth on F'"
    kinkmin = ("A local minimum of J can sit on a kink (a convex kink: the slope jumps up "
               "across it), and the critical-point argument does not see it")
    rows = [
        LemmaApplicability(
            "lemma1", DOES_NOT_APPLY if not smooth else APPLIES_MODIFIED,
            "The argument (||B|| > ||A|| gives grad J != 0 when a pair is in D(q)) holds where J "
            "is differentiable, with A = grad_q sum_j f(q_j) = 2 alpha (||q_j - x|| - r_s) u_j "
            "+ grad sigma_j^2: eq 17's closed form 4N(2R - r_s)^2 does not bound it; L(delta) "
            "needs sup ||A|| over E (quantity sup ||grad_q sum f||^2). "
            + (nonsmooth + ": " + kinkmin + ("; that sup is infinite here" if shadows else "")
               + "." if not smooth else "That sup is finite here.")),
        LemmaApplicability(
            "lemma2", DOES_NOT_APPLY,
            "Lemma 2 uses J = 0 at the goal. Here inf J > 0, and at a minimiser of J the "
            "critical-point equation kappa beta' grad J = J grad beta' (eq 28) fails unless "
            "grad beta' = 0: the minima of phi are displaced from those of J by O(1/kappa), "
            "which is why the goal set is J < inf J + delta."),
        LemmaApplicability(
            "lemma3", APPLIES,
            "On dF' (beta' = 0) grad phi is proportional to -J grad beta' and J >= inf J > 0, "
            "so there is no critical point on the boundary whenever grad beta' != 0 there (the "
            "valid-workspace assumption); collision avoidance follows as printed."),
        LemmaApplicability(
            "lemma4", DOES_NOT_APPLY if not smooth else APPLIES_MODIFIED,
            "The proof (at a critical point kappa = J ||grad beta'|| / (beta' ||grad J||), eq "
            "32) only needs J > 0 and grad J != 0 on F3; it holds with F3 built from the "
            "tracking set J < inf J + delta (sound lower side of inf J) where J is "
            "differentiable. "
            + (nonsmooth + ": " + kinkmin
               + "." if not smooth else "J is differentiable on F'.")
            + " The exact collinear critical point of the packet-dropping J (T infinite for "
            "N >= 2) does not carry over as an exact witness: sigma^2 breaks its symmetry."),
        LemmaApplicability(
            "lemma5", DOES_NOT_APPLY if not smooth else APPLIES_MODIFIED,
            "Lemma 5 bounds -Gamma / |Xi| near obstacles with hess J (eqs 41-43). Here hess J "
            "includes hess sigma^2: "
            + ("every tangent ray from the base station touches its obstacle's rim, so every "
               "shell B'_ij(eps) of an attenuating obstacle meets a ray where hess sigma^2 is "
               "unbounded with both signs; inf -Gamma / |Xi| is -inf and eps_1 cannot be "
               "positive." if shadows else
               nonsmooth + ": hess J has a Dirac mass there and " + kinkmin + "."
               if not smooth else
               "with no kink it is bounded and the bound of inf -Gamma/|Xi| applies with "
               "sigma^2 in Gamma.")),
        LemmaApplicability(
            "lemma6", DOES_NOT_APPLY if not smooth else APPLIES_MODIFIED,
            "The argument (d phi/dt < 0 outside the tracking set, eqs 45-49) carries over with "
            "F3 from the tracking set; grad_x J has only the tracking term (sigma^2 does not "
            "depend on x) and J > 0 everywhere, so the remark on J = 0 is moot. It needs a "
            "finite T (Lemma 4)"
            + (" and phi differentiable along the trajectory: " + nonsmooth + "."
               if not smooth else ".")),
        LemmaApplicability(
            "validity", APPLIES,
            "The valid-workspace assumptions are about the obstacle function and the targets' "
            "geometry only; for this receiver beta is that of the real workspace (no virtual "
            "obstacles, eq 51's text), so they apply unchanged."),
        LemmaApplicability(
            "navigation", APPLIES if smooth else APPLIES_MODIFIED,
            "The navigation-function certificate (psi = log J - log(beta')/kappa, DESIGN 6) "
            "needs J > 0 (true everywhere here) and J in C^2 where a leaf is closed as a saddle. "
            + ("That holds." if smooth else nonsmooth + ". Its claims are re-derived from sound "
               "enclosures of the derivatives (a kink gives Heaviside [0, 1] and DiracDelta "
               "[0, inf] factors): the no-critical-point claim proves psi strictly monotone "
               "along a direction on every segment of its box, which holds across a kink (J "
               "is continuous, and absolutely continuous along segments), and a box that "
               "straddles a convex kink is never closed as a saddle (its curvature enclosure "
               "is unbounded above). What it does not give on the kinks is the flow: grad phi "
               "jumps there (and is unbounded near the tangent rays), so the trajectories that "
               "cross them need a nonsmooth (Filippov) argument the toolkit does not make.")),
    ]
    return tuple(rows)
