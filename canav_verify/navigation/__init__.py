"""The navigation-function certificate NF(kappa, delta) (DESIGN section 6, issue 14).

Public API (lazy imports, so that :mod:`.recheck` never loads the bound engine)::

    prove_navigation(prepared, *, kappa, delta, max_boxes, budget_s, seed) -> NavigationResult
    recheck_navigation(record, prepared_or_workspace) -> list[str]      # arb; [] = verified
    find_kappa(prepared, *, delta, kappa_lo, kappa_hi, ...) -> KappaBracket
    navigation_conditions(result, ...) -> dict                          # conditions.navigation
"""

from __future__ import annotations

import importlib

__all__ = ["KappaBracket", "NavigationResult", "find_kappa", "navigation_conditions",
           "prove_navigation", "recheck_navigation"]

_WHERE = {"NavigationResult": "prover", "prove_navigation": "prover",
          "recheck_navigation": "recheck", "KappaBracket": "kappa", "find_kappa": "kappa",
          "navigation_conditions": "conditions"}


def __getattr__(name):
    if name in _WHERE:
        return getattr(importlib.import_module(f"canav_verify.navigation.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'canav_verify.navigation' has no attribute {name!r}")
