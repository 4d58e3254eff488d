"""The prover's claim evaluators over ``(a, x)``, ``a_j = q_j - x`` (NEAR's tree, :mod:`.relative`)."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from canav_verify.bounds._compile import point_function
from canav_verify.bounds.contractor import Contractor
from canav_verify.intervals.printer import interval_lambdify
from canav_verify.navigation.critical_hc4 import critical_relations
from canav_verify.navigation.evaluators import HC4_STAGES, ClaimEvaluators
from canav_verify.navigation.relative import shift_all

__all__ = ["RelativeEvaluators"]


class RelativeEvaluators(ClaimEvaluators):
    """:class:`.evaluators.ClaimEvaluators` reading boxes over ``(a, x)``: every compiled
    expression is the model's at ``q = a + x`` (:func:`shifted`)."""

    relative = True

    def _shift(self, exprs) -> list:
        return shift_all(self.region.model, exprs)

    @cached_property
    def _cone(self):
        return interval_lambdify(self.syms, self._shift(self.cone.exprs), name="nav_cone")

    @cached_property
    def _angular(self):
        return interval_lambdify(self.syms, self._shift(self.angular.exprs), name="nav_angular")

    @cached_property
    def _angular_at(self):
        return point_function(self.syms, self._shift(self.angular.exprs))

    @cached_property
    def _pieces3(self):
        return interval_lambdify(self.syms, self._shift(self.third.exprs), name="nav_pieces3")

    @cached_property
    def _g(self):
        return interval_lambdify(self.syms, self._shift(self.region.constraints),
                                 name="nav_region")

    @cached_property
    def _pieces(self):
        return interval_lambdify(self.syms, self._shift(self.layout.exprs), name="nav_pieces")

    @cached_property
    def _pieces_at(self):
        return point_function(self.syms, self._shift(self.layout.exprs))

    def critical_empty(self, lo, hi, kappa, stages=HC4_STAGES) -> np.ndarray:
        """:meth:`ClaimEvaluators.critical_empty` over the shifted relations."""
        if kappa not in self._hc4:
            rel = critical_relations(self.region, kappa)
            self._hc4[kappa] = (Contractor(self.syms, self._shift([e for e, _, _ in rel])),
                                [(float(a) if a is not None else -np.inf,
                                  float(b) if b is not None else np.inf) for _, a, b in rel])
        return super().critical_empty(lo, hi, kappa, stages)
