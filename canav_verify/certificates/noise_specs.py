"""Quantity specs of the communication-noise receiver (eq 51): ``inf J`` over F' and Lemma 1's
``sup ||A||^2``. They live in the certificate layer (they build :class:`QuantitySpec` over the
paper's regions); :mod:`canav_verify.channel.goal_set` keeps the channel-side formulas."""

from __future__ import annotations

import sympy as sp

from canav_verify.certificates.paper_regions import Target, region_F_prime
from canav_verify.certificates.quantities import QuantitySpec, e_region
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = ["inf_J_spec", "sup_A_norm2_spec"]


def inf_J_spec(prepared, *, weight: float = 1.0):
    """``inf J`` over ``F'`` with ``x`` over the target region (its sound side is the lower one).

    Parameters
    ----------
    prepared : Prepared
        A communication-noise workspace after the channel step.
    weight : float, optional
        Share of the certify time budget.

    Returns
    -------
    QuantitySpec
        Named ``inf_J``.
    """
    reg = prepared.workspace.target.region
    c = prepared.to_centred(reg.center)
    target = Target((float(c[0]), float(c[1])), float(reg.radius))
    region = region_F_prime(prepared.model, target=target)
    return QuantitySpec("inf_J", "inf", region, prepared.model.J, weight,
                        "eq 51: inf J over F', x in the target region (> 0 for the "
                        "communication-noise receiver; its sound lower side sets the tracking "
                        "set J < inf J + delta)")


def sup_A_norm2_spec(prepared, *, weight: float = 0.5):
    """Lemma 1's ``sup ||A||^2`` over ``E`` for eq 51, with ``A = grad_q sum_j f(q_j)``.

    ``A_j = 2 alpha (||q_j - x|| - r_s) u_j + grad sigma_j^2`` (``u_j`` as UnitX/UnitY, bounded
    where ``q_j = x``). eq 17's ``4 sum (||q_j - x|| - r_s)^2`` is its packet-dropping special
    case (``alpha = 1``, ``sigma^2 = 0``) and does not bound it here.

    Returns
    -------
    QuantitySpec
        Named ``sup_A_norm2``, over E with x in the target region.
    """
    m = prepared.model
    alpha = m.spec.alpha_value
    total = sp.Integer(0)
    for j in range(m.N):
        qx, qy = m.robot(j)
        ax, ay = qx - m.x[0], qy - m.x[1]
        c = 2 * alpha * (sp.sqrt(ax**2 + ay**2) - m.spec.r_s)
        s2 = m._noise_terms[j] if m._noise_terms else sp.Integer(0)
        gx = c * UnitX(ax, ay) + sp.diff(s2, qx)
        gy = c * UnitY(ax, ay) + sp.diff(s2, qy)
        total += gx**2 + gy**2
    return QuantitySpec("sup_A_norm2", "sup", e_region(prepared), total, weight,
                        "Lemma 1 for eq 51: sup ||grad_q sum_j f(q_j)||^2 over E, x in the "
                        "target region (f includes sigma^2; eq 17 does not bound it)")
