"""The search options of :func:`~canav_verify.bounds.engine.bound_sup` and ``bound_inf``, as one
frozen object instead of a dozen repeated keyword arguments.

``bound_sup(f, region, options=SearchOptions(budget_s=5, split="absolute"))`` is
``bound_sup(f, region, budget_s=5, split="absolute")``; the engine validates every field (the
error names it). ``options.replace(max_boxes=1)`` gives a variant.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["SearchOptions"]


@dataclass(frozen=True)
class SearchOptions:
    """Budgets and strategy of one branch and bound (defaults: those of ``bound_sup``).

    Attributes
    ----------
    budget_s : float
        Wall-clock budget in seconds.
    max_boxes : int
        Boxes the search may process.
    gap, atol : float
        Stop when the bracket is this tight (relative, absolute).
    seed : int
        Seed of the witness search.
    progress : callable, optional
        Called as the search advances.
    batch, max_open : int
        Boxes evaluated per step; open boxes kept at most.
    n_samples, n_starts : int
        Witness search: random samples, local optimisations.
    split : str
        Bisection rule (``"scaled"``, ``"absolute"``, ``"smear"``).
    centered : bool
        Add mean-value forms and the Lagrangian relaxation.
    contract : bool
        Narrow boxes by HC4-revise constraint propagation (:mod:`.contractor`).
    cut_gap : float
        With ``contract``: the share of the gap the objective cut may spend (``0`` to ``0.5``).
    split_levels : int
        Multisection: up to this many bisections of a popped box per step (``1``: plain).
    pattern : bool
        With ``contract``: boundary restoration and pattern moves in the compass witness search.
    contract_rounds : int
        With ``contract``: forward-backward rounds per contraction.
    vertex : bool
        For a sup of a norm of affine vectors times factors: also the vertex enclosure
        (:mod:`.vertex`).
    taylor : bool
        For a sup of a product of clamps and square roots: the second-order Taylor bound of
        ``log f`` and the monotonicity test (:mod:`.taylor`).
    starts : tuple of tuple of float
        Witness candidates (points in the region's dimensions) tried before the first batch.
    """

    budget_s: float = 60.0
    max_boxes: int = 2_000_000
    gap: float = 1e-2
    atol: float = 0.0
    seed: int = 0
    progress: Callable | None = None
    batch: int = 1024
    max_open: int = 1_000_000
    n_samples: int = 2048
    n_starts: int = 8
    split: str = "scaled"
    centered: bool = False
    contract: bool = False
    cut_gap: float = 0.0
    split_levels: int = 1
    pattern: bool = False
    contract_rounds: int = 2
    vertex: bool = False
    taylor: bool = False
    starts: tuple = ()

    def replace(self, **changes) -> SearchOptions:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def keywords(self) -> dict:
        """The fields as the keyword arguments of ``bound_sup`` / ``bound_inf``."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
