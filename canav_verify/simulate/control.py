"""Control laws: the paper's ``u = -mu grad_q phi``, its footnote-3 gain schedule, ``-mu grad psi``.

The paper's law (the control signals after eq 27, used by Lemma 6) has ``mu`` given as
``log10_mu``, which certified gains may push to 300 or beyond, while ``||grad_q phi||`` can be
``1e-300`` or smaller for large ``kappa``. The speed is therefore combined in log space from the
log-magnitude and unit direction of ``grad_q phi`` that
:class:`~canav_verify.symbolic.logphi.LogPhiEvaluator` returns::

    ln ||u|| = ln mu + ln ||grad_q phi||,      u = -exp(ln ||u||) * direction.

A speed that is not representable in double precision is never silently turned into 0 or inf:
:func:`velocity` reports, per configuration, whether the speed underflowed (the robots would not
move although ``grad phi != 0``) or overflowed (the speed is clipped to the largest double and
flagged); the simulators carry these flags into the run's result.

The three laws a workspace file chooses (``[simulation] law``) and how they relate to the paper.
With ``t = ln beta' - kappa ln J``, ``psi = ln J - (ln beta') / kappa = -t / kappa`` and
``w = J^kappa / (J^kappa + beta') = sigmoid(-t)``, eq 27 gives ``phi^kappa = sigmoid(kappa psi)``
and hence ``grad phi = phi (1 - w) grad psi``: the three velocities are positive multiples of one
another at every configuration,

* ``"paper"``: ``u = -mu grad phi`` (the law after eq 27, the one Lemmas 3-6 are about);
* ``"scheduled"``: ``u = -mu grad phi / (1 - w) = -mu phi grad psi`` (footnote 3 allows a
  time-varying ``mu``; this one cancels phi's saturation, see below);
* ``"psi"``: ``u = -mu grad psi = -mu (grad J / J - grad beta' / (kappa beta'))``, computed in
  log space (``ln ||grad psi|| = ln ||grad phi|| - ln phi + softplus(-t)``), finite at any kappa.

Because the directions agree, for a static target the three laws trace the same paths (at
different speeds along them) and have the same critical points; only the paper's law stalls on
phi's plateau (``J^kappa >> beta'``, phi = 1 to double precision), where its speed underflows.
With a moving target the paths differ (the robots lag the target by a different amount).
The speeds differ where it matters numerically: at the ring of minima ``J = 0``, ``psi = -inf``
and ``||grad psi|| ~ 2 / dist`` is unbounded, so ``"psi"`` needs the speed cap ``v_max`` and
then chatters across the ring (amplitude ``v_max dt`` with RK4; the adaptive integrator crawls
there), while ``"scheduled"`` is ``-mu phi grad psi ~ -mu beta'^(-1/kappa) grad J`` near
``J = 0``: smooth, zero at the minima. The bundled paper scenarios therefore use
``"scheduled"``.

Offered for comparison (API only, labelled as not the paper's law in every result):

* ``"normalized"``: ``u = -v_max grad phi / ||grad phi||`` (constant speed ``v_max``, the direction
  of the paper's law);
* ``"scheduled"``: a gain-scheduled ``mu`` (the paper's footnote 3 allows a time-varying ``mu``)
  that cancels the saturation of phi:

      mu_eff = mu (J^kappa + beta') / beta' = mu (1 + e^(-t)),   t = ln beta' - kappa ln J,

  optionally capped so that the speed is at most ``v_max``. Since
  ``grad phi = -(phi sigmoid(t) / kappa) grad t`` (eq 27 written as
  ``phi = (1 + e^t)^(-1/kappa)``), the velocity is ``mu (phi / kappa) grad t``: the paper's
  direction, smooth, zero exactly at the critical points of phi, and equal to the paper's law
  wherever ``J^kappa << beta'`` (near F_d), while on the plateaus where ``J^kappa >> beta'``
  (phi = 1 to double precision, the paper's speed underflows) the robots still move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from canav_verify.errors import ArgumentError

__all__ = ["ControlLaw", "LAWS", "velocity", "law_velocity", "LOG_MAX_SPEED", "LOG_MIN_SPEED"]

LAWS = ("paper", "scheduled", "psi")
"""The laws a workspace file and ``canav simulate --law`` choose from."""

RELATION = {
    "paper": "the paper's law after eq 27 (u = -mu grad phi), the one Lemmas 3-6 certify",
    "scheduled": "footnote 3's time-varying gain: u = -mu grad phi / (1 - w) = -mu phi grad psi,"
                 " w = J^kappa / (J^kappa + beta'); the paper's directions without phi's "
                 "plateau",
    "psi": "u = -mu grad psi, psi = ln J - ln(beta')/kappa; grad phi = phi (1 - w) grad psi, so "
           "for a static target the paper's paths without phi's plateau",
    "normalized": "constant speed along the paper's direction (not a law of the paper)",
}
"""How each law relates to the paper's (in results and the report)."""

LOG_MAX_SPEED = math.log(np.finfo(float).max) - 1.0
"""Largest ``ln ||u||`` that is computed without overflow (a larger one is clipped and flagged)."""
LOG_MIN_SPEED = math.log(np.finfo(float).tiny)
"""Smallest ``ln ||u||`` that is a normal double (below it the velocity underflows: flagged)."""

_LN10 = math.log(10.0)


@dataclass(frozen=True)
class ControlLaw:
    """A control law for the robots.

    Parameters
    ----------
    kind : {"paper", "scheduled", "psi", "normalized"}
        ``"paper"`` is ``u = -mu grad_q phi``; the others are different laws (see the module).
    log10_mu : float
        ``log10`` of the paper's gain ``mu`` (used by ``"paper"`` and ``"scheduled"``).
    v_max : float or None
        Speed (m/s) of ``"normalized"`` (required) and optional cap of ``"scheduled"``.
    """

    kind: Literal["paper", "scheduled", "psi", "normalized"] = "paper"
    log10_mu: float = 0.0
    v_max: float | None = None

    def __post_init__(self):
        if self.kind not in LAWS + ("normalized",):
            raise ArgumentError(
                f"law.kind: must be 'paper', 'scheduled', 'psi' or 'normalized', got "
                f"{self.kind!r}")
        if not (isinstance(self.log10_mu, (int, float)) and math.isfinite(self.log10_mu)):
            raise ArgumentError(f"law.log10_mu: must be finite, got {self.log10_mu!r}")
        if self.kind == "normalized" and self.v_max is None:
            raise ArgumentError("law.v_max: the 'normalized' law needs a speed v_max > 0")
        if self.v_max is not None and not (isinstance(self.v_max, (int, float))
                                           and math.isfinite(self.v_max) and self.v_max > 0):
            raise ArgumentError(f"law.v_max: must be a finite number > 0, got {self.v_max!r}")

    @property
    def is_paper(self) -> bool:
        """Whether this is the paper's law (the one the certificates are about)."""
        return self.kind == "paper"

    @property
    def label(self) -> str:
        """A human-readable description, marking the laws that are not the paper's."""
        if self.kind == "paper":
            return f"paper: u = -mu grad phi, log10 mu = {self.log10_mu:g}"
        if self.kind == "normalized":
            return (f"NOT the paper's law: normalized gradient, u = -{self.v_max:g} "
                    "grad phi / ||grad phi||")
        cap = "" if self.v_max is None else f", speed capped at {self.v_max:g} m/s"
        if self.kind == "psi":
            return (f"NOT the paper's law: u = -mu grad psi, psi = ln J - ln(beta')/kappa "
                    f"(the paper's direction), log10 mu = {self.log10_mu:g}{cap}")
        return (f"footnote 3's gain schedule, not the certified law: mu = 10^{self.log10_mu:g} "
                f"(J^kappa + beta') / beta'{cap}")

    def to_dict(self) -> dict:
        """Plain-data form (JSON types)."""
        return {"kind": self.kind, "log10_mu": self.log10_mu, "v_max": self.v_max,
                "label": self.label, "is_paper": self.is_paper,
                "relation": RELATION[self.kind]}


def law_velocity(law: ControlLaw, res, kappa: float):
    """:func:`velocity` from a :class:`~canav_verify.symbolic.logphi.LogPhiResult` at ``kappa``."""
    return velocity(law, res.log_grad_q_norm, res.grad_q_dir,
                    res.log_beta - kappa * res.log_J, log_phi=res.log_phi)


def velocity(law: ControlLaw, log_grad_norm: np.ndarray, direction: np.ndarray,
             t: np.ndarray | None = None, log_phi: np.ndarray | None = None):
    """Robot velocities from ``grad_q phi`` given as log-magnitude and unit direction.

    Parameters
    ----------
    law : ControlLaw
    log_grad_norm : ndarray (batch,)
        ``ln ||grad_q phi||`` (``-inf`` where the gradient is 0, NaN outside F).
    direction : ndarray (batch, 2N)
        Unit direction of ``grad_q phi``.
    t : ndarray (batch,), optional
        ``ln beta' - kappa ln J`` (required by ``"scheduled"`` and ``"psi"``).
    log_phi : ndarray (batch,), optional
        ``ln phi`` (required by ``"psi"``).

    Returns
    -------
    u : ndarray (batch, 2N)
        Velocities (NaN where the input is NaN).
    log_speed : ndarray (batch,)
        ``ln ||u||`` before clipping.
    underflow, overflow : ndarray of bool (batch,)
        The speed is below the smallest normal double although the gradient is not 0 / above
        :data:`LOG_MAX_SPEED` (then clipped to it).
    """
    lg = np.asarray(log_grad_norm, dtype=float)
    if law.kind == "paper":
        ls = law.log10_mu * _LN10 + lg
    elif law.kind == "normalized":
        ls = np.where(np.isneginf(lg), -np.inf, math.log(law.v_max) + 0.0 * lg)
    else:
        if t is None:
            raise ArgumentError(f"t: the {law.kind!r} law needs t = ln beta' - kappa ln J")
        with np.errstate(invalid="ignore"):
            # 1 / (1 - w) = 1 + e^(-t): ln ||grad phi / (1 - w)|| = ln ||grad phi|| + softplus(-t)
            ls = law.log10_mu * _LN10 + np.logaddexp(0.0, -np.asarray(t, dtype=float)) + lg
            if law.kind == "psi":
                if log_phi is None:
                    raise ArgumentError("log_phi: the 'psi' law needs ln phi")
                ls = ls - np.asarray(log_phi, dtype=float)  # grad psi = grad phi / (phi (1 - w))
        if law.v_max is not None:
            ls = np.minimum(ls, math.log(law.v_max))
    with np.errstate(invalid="ignore"):
        underflow = (ls < LOG_MIN_SPEED) & np.isfinite(lg)
        overflow = ls > LOG_MAX_SPEED
        clipped = np.minimum(ls, LOG_MAX_SPEED)
    with np.errstate(under="ignore"):
        speed = np.exp(clipped)
    return -speed[:, None] * direction, ls, underflow, overflow
