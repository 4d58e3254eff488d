"""The paper's conditions, one module each, and the registry every consumer loops over.

``certify`` bounds every condition's quantities and derives each condition; the checker
re-checks each one; the report's verdict table asks each for its advice. Each verdict rule is
written once, in its condition's module, and used by all three.

The condition protocol
----------------------
A condition is a module (or any object) with:

``KEY``
    The key under ``certificate["conditions"]`` (and of the :class:`ConditionsModel` field).
``TITLE``
    Its short name with equation numbers, e.g. ``"Lemma 4 (eqs 32-36)"``.
``MODEL``
    Its pydantic schema model (in :mod:`canav_verify.certificates.schema`).
``quantities(prepared, *, delta, epsilon) -> list[Quantity]``
    The sups and infs it needs, each over a :class:`RegionRef` (the engine builds the region
    in :mod:`canav_verify.certificates.paper_regions`, the checker builds its own from the name).
``derive(ctx: Context) -> Derived``
    Its typed model (verdict and numbers) and its findings, from the recorded brackets
    ``ctx.quantities`` (file frame), the conditions before it ``ctx.conditions`` and, for a
    condition with its own proof record, ``ctx.own``.
``findings(ctx, model) -> tuple[FindingModel, ...]``
    The findings of a derived model: the checker calls it on the recorded model and rejects a
    certificate whose findings differ.
``recheck(ctx: CheckContext, model) -> list[Check]``
    The checker's re-check of the recorded model: every derived number re-derived in another
    arithmetic (arb, exact rationals) and the verdict re-decided by the same rule as ``derive``.
``advice(model, quantities, fmt, *, n_robots, epsilon) -> Advice``
    The summary row: what is decided and what would make it hold (``fmt`` formats numbers
    rounded outward: ``fmt.up``, ``fmt.down``, ``fmt.point``, ``fmt.bracket``).

and optionally, for a condition that brings its own proof record instead of (or besides)
brackets of quantities:

``PROVER``
    ``"package.module:function"``, called by ``certify`` as ``function(prepared, *, delta,
    epsilon, budget_s, seed)``; the record it returns reaches ``derive`` as ``ctx.own``, and its
    ``record.proofs`` (name -> ``(result, region)`` with ``result.tree``) are written to
    ``certificate["proof"]`` under names starting with ``KEY + ":"``. It is named by a string so
    that importing a condition never imports the bound engine (the checker imports every
    condition, and must stay free of the engine: ``tests/test_checker_imports.py``).
``WEIGHT``
    The prover's share of the time budget, against the quantities' weights.

A sixth condition, for example the navigation-function certificate (issue 14), slots in as::

    # canav_verify/certificates/conditions/navigation.py
    from canav_verify.certificates.conditions._base import Advice, Check, Derived
    from canav_verify.certificates.schema import NavigationModel   # add to ConditionsModel

    KEY, TITLE, MODEL = "navigation", "phi is a navigation function (Thm 1)", NavigationModel
    PROVER = "canav_verify.navigation:prove"   # its own proof, in its own package
    WEIGHT = 2.0

    def quantities(prepared, *, delta, epsilon):
        return []

    def derive(ctx):
        rec = ctx.own                          # what canav_verify.navigation.prove returned
        model = NavigationModel(verdict=rec.verdict, ...)
        return Derived(model, findings(ctx, model))

    def findings(ctx, model):
        return ()

    def recheck(ctx, model):
        # replay the recorded trees with the checker's tools, or a checker of its own
        # (which must not import the bound engine either)
        return [ctx.tools.replay_empty(n, t) for n, t in ctx.proof.items()
                if n.startswith("navigation:")]

    def advice(model, quantities, fmt, *, n_robots, epsilon):
        return Advice(TITLE, "phi Morse, no critical point off F_d", "", None, "κ", ..., "...")

and one line in :data:`CONDITIONS` below.
"""

from __future__ import annotations

from canav_verify.certificates.conditions import (
    lemma1,
    lemma4,
    lemma5,
    lemma6,
    moving_target,
    navigation,
    noise_goal,
    validity,
)
from canav_verify.certificates.conditions._base import (
    Advice,
    Check,
    CheckContext,
    Context,
    Derived,
    Quantity,
    RegionRef,
)
from canav_verify.certificates.conditions.noise_goal import (
    condition_findings,
    derive_condition,
    recheck_condition,
)
from canav_verify.certificates.exact_forms import with_exact_forms
from canav_verify.certificates.verdicts import HOLDS, combine

__all__ = ["CONDITIONS", "NAVIGATION_ROUTE", "PAPER_ROUTE", "overall", "QUANTITY_ORDER", "Advice", "Check", "CheckContext", "Context",
           "Derived", "Quantity", "RegionRef", "by_key", "condition_findings",
           "derive_condition", "quantities", "recheck_condition"]

CONDITIONS = (noise_goal, lemma1, lemma4, lemma5, lemma6, validity, navigation, moving_target)
"""Every condition, in the order of the certificate and the report (Lemma 6 uses Lemma 4).
``noise_goal`` (eq 51's goal set, issue 17) is None for the packet-dropping receiver; certify,
the checker and the report call :func:`derive_condition`, :func:`recheck_condition` and
:func:`condition_findings`, which replace the verdict of a lemma that does not apply to eq 51."""

PAPER_ROUTE = ("lemma1", "lemma4", "lemma5", "lemma6", "validity")
"""The paper's sufficient conditions: together they certify the paper's law (Thm 1)."""

NAVIGATION_ROUTE = ("navigation", "moving_target")
"""The repaired route (DESIGN 6): phi is a navigation function, and psi decreases on F3 when the
target moves (trivially for a static target)."""

QUANTITY_ORDER = (noise_goal, lemma1, lemma4, lemma6, lemma5, validity, navigation,
                  moving_target)
"""The order the quantities are bounded and recorded in (eq 51's ``inf_J`` first: the later
regions are built from its sound side; Lemma 5's ``eps_ij`` last)."""


_RANK = {"holds": 2, "inconclusive": 1, "fails": 0, "not-applicable": -1}


def overall(conditions) -> tuple[str, str]:
    """The certificate's verdict and the route that decides it.

    A deployment is certified when either route holds entirely: the paper's Lemmas 1-6 with the
    valid-workspace assumptions, or the navigation-function certificate together with the
    moving-target condition. Otherwise the verdict is the better of the two routes' verdicts
    (``fails`` only when both are refuted). The route is ``"paper"``, ``"navigation"`` or
    ``"none"``.
    """
    paper = combine(conditions[k].verdict for k in PAPER_ROUTE)
    nav_parts = [conditions.get(k) for k in NAVIGATION_ROUTE]
    if paper == HOLDS:
        return HOLDS, "paper"
    if any(p is None for p in nav_parts):
        return paper, "none"
    nav = combine(p.verdict for p in nav_parts)
    if nav == HOLDS:
        return HOLDS, "navigation"
    return max(paper, nav, key=_RANK.__getitem__), "none"


def by_key(key: str):
    """The condition module of ``key``."""
    for c in CONDITIONS:
        if c.KEY == key:
            return c
    raise KeyError(key)


def quantities(prepared, *, delta, epsilon, of=None) -> list[Quantity]:
    """Every condition's quantities, in :data:`QUANTITY_ORDER` (``of``: those conditions only),
    with their proved exact forms (:mod:`canav_verify.certificates.exact_forms`, issue 16)."""
    # issue 16 (brackets): exact forms on the region, seen alike by certify and the checker
    return [with_exact_forms(prepared, q, delta=delta, epsilon=epsilon)
            for c in QUANTITY_ORDER if of is None or c in of
            for q in c.quantities(prepared, delta=delta, epsilon=epsilon)]
