"""The region of NF(kappa, delta): ``(q, x)`` with q in the interior of F', ``J >= delta`` and x
in the workspace file's target disc.

Shared by the prover and the arb re-check (no bound-engine import): the box dimensions, the root
box, the constraint expressions in the order of the record's ``constraint`` indices, and the
SymPy symbols of the evaluators (``q``, ``x``, then ``kappa``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import sympy as sp

from canav_verify.errors import ArgumentError
from canav_verify.symbolic.psi import psi_model

__all__ = ["NavigationRegion", "navigation_region"]


@dataclass(frozen=True, eq=False)
class NavigationRegion:
    """Boxes over ``(q, x)`` for one prepared workspace.

    Attributes
    ----------
    prepared : Prepared
    delta : float
        ``J >= delta`` (an exact double).
    disc_center : tuple of float
        Target disc centre, model frame (computed as ``file centre - effective centre`` in
        IEEE doubles; the record stores it and the re-check recomputes it).
    disc_radius : float
    """

    prepared: object
    delta: float
    disc_center: tuple
    disc_radius: float

    @property
    def model(self):
        """The SymPy model."""
        return self.prepared.model

    @cached_property
    def psi(self):
        """The :class:`~canav_verify.symbolic.psi.PsiModel`."""
        return psi_model(self.model)

    @property
    def n_robots(self) -> int:
        """N."""
        return self.model.N

    @property
    def dim(self) -> int:
        """``2N + 2``."""
        return self.model.dim + 2

    @cached_property
    def symbols(self) -> tuple:
        """Evaluator arguments: ``q``, ``x``, ``kappa``."""
        return (*self.model.q, *self.model.x, self.model.kappa)

    @cached_property
    def root(self) -> tuple[np.ndarray, np.ndarray]:
        """Root box: ``|q_i| <= R' - r_i`` per coordinate, x over the disc's bounding box."""
        s = self.model.spec
        lo, hi = [], []
        for r in s.robot_radii:
            m = float(s.R - r)
            lo += [-m, -m]
            hi += [m, m]
        c, rt = self.disc_center, self.disc_radius
        lo += [c[0] - rt, c[1] - rt]
        hi += [c[0] + rt, c[1] + rt]
        # widen by one ulp: the float ends must contain the exact region
        return (np.nextafter(np.array(lo), -np.inf), np.nextafter(np.array(hi), np.inf))

    @cached_property
    def constraints(self) -> tuple:
        """Expressions ``g_k``; the region is ``g_k > 0`` for the beta'_ij (pair-key order),
        ``g_P = J - delta >= 0`` and ``g_{P+1} = rt^2 - ||x - c||^2 >= 0``."""
        m = self.model
        betas = tuple(m.beta_terms[k] for k in m.pair_keys)
        c = [sp.Rational(v) for v in self.disc_center]
        rt = sp.Rational(self.disc_radius)
        disc = rt**2 - (m.x[0] - c[0]) ** 2 - (m.x[1] - c[1]) ** 2
        return (*betas, m.J - sp.Rational(self.delta), disc)

    @property
    def n_pairs(self) -> int:
        """P, the number of beta'_ij factors."""
        return len(self.model.pair_keys)

    def describe(self) -> dict:
        """The region as certificate JSON (file frame for the disc)."""
        ws = self.prepared.workspace
        return {"q": "interior of F' (every beta'_ij > 0, real and virtual obstacles, R')",
                "J_at_least": self.delta,
                "target_disc": {"center": list(ws.target.region.center),
                                "radius": float(ws.target.region.radius)},
                "dimensions": [str(s) for s in self.symbols[:-1]]}


def navigation_region(prepared, *, delta: float) -> NavigationRegion:
    """The :class:`NavigationRegion` of a prepared workspace for ``J >= delta``."""
    if not hasattr(prepared, "model") or not hasattr(prepared, "workspace"):
        raise ArgumentError(f"prepared: must be a Prepared workspace, got "
                            f"{type(prepared).__name__}")
    try:
        delta = float(delta)
    except (TypeError, ValueError) as err:
        raise ArgumentError(f"delta: must be a number, got {delta!r}") from err
    if not (np.isfinite(delta) and delta > 0):
        raise ArgumentError(f"delta: must be finite and > 0, got {delta!r}")
    reg = prepared.workspace.target.region
    c = prepared.to_centred(np.asarray(reg.center, dtype=float))
    # the float centre may differ from the exact one by rounding: certify a slightly larger disc
    rt = float(reg.radius) * (1 + 1e-12) + 1e-12 * (1 + float(np.abs(c).max()))
    return NavigationRegion(prepared, delta, (float(c[0]), float(c[1])), rt)
