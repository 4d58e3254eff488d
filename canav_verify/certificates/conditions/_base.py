"""The types every condition module shares: quantity definitions, contexts, derived results.

Nothing here imports the bound engine: the checker loops over the same conditions.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

from canav_verify.certificates.schema import BracketModel, DerivedModel, FindingModel
from canav_verify.errors import ArgumentError

__all__ = ["Advice", "Check", "CheckContext", "Context", "Derived", "Quantity", "RegionRef",
           "derived", "echo", "num", "pair", "unnum"]


@dataclass(frozen=True)
class RegionRef:
    """The description of a paper region a quantity is bounded over.

    ``name`` is what the certificate records as the bracket's ``region``; the engine side builds
    the region from it in :mod:`canav_verify.certificates.paper_regions`, the checker builds its own
    from the recorded name alone.

    Attributes
    ----------
    name : str
        ``"E"``, ``"E & D(q) != {}"``, ``"F3(delta, epsilon)"`` or
        ``"F' & B'[robot<i>-obstacle<o>](eps_s) - F_d"``.
    """

    name: str


@dataclass(frozen=True)
class Quantity:
    """One bounded quantity (a sup or an inf of a SymPy expression over a paper region).

    Attributes
    ----------
    name : str
        Canonical name (the key under ``certificate["quantities"]``).
    kind : {"sup", "inf"}
    region : RegionRef
    expr : sympy.Expr or callable
        The expression, or ``floor -> expr`` for quantities that use the proved
        ``inf ||grad J||`` as a floor of ``||grad J||``.
    weight : float
        Share of the time budget.
    description : str
        What it is, with the paper's equation numbers.
    """

    name: str
    kind: str
    region: RegionRef
    expr: object
    weight: float
    description: str


@dataclass(frozen=True)
class Context:
    """What a condition derives from: the prepared workspace and the recorded brackets.

    Attributes
    ----------
    prepared : canav_verify.pipeline.Prepared
    quantities : mapping of str to BracketModel
        Every bracket as the certificate records it (file frame).
    conditions : mapping of str to BaseModel
        The conditions derived before this one (registry order), by key.
    own : object, optional
        The condition's own proof record (what its prover returned).
    """

    prepared: Any
    quantities: Mapping[str, BracketModel]
    conditions: Mapping[str, BaseModel]
    own: Any = None

    def bracket(self, name: str) -> tuple[float, float]:
        """``(lower, upper)`` of a recorded bracket, as floats."""
        b = self.quantities[name]
        return unnum(b.lower), unnum(b.upper)


@dataclass(frozen=True)
class CheckContext:
    """What a condition's re-check gets from the checker.

    Attributes
    ----------
    prepared : canav_verify.pipeline.Prepared
    quantities : mapping of str to BracketModel
        The recorded brackets (their sound sides already re-proved by the checker).
    conditions : mapping of str to BaseModel
        Every recorded condition, by key.
    proof : mapping
        The certificate's recorded proof trees, by name.
    tools : object
        The checker's own machinery, for conditions with their own proof record:
        ``tools.replay_empty(name, tree_dict) -> Check`` re-proves an emptiness tree over the
        region the checker builds from ``name``; ``tools.witness_in(label, region_name,
        witness) -> Check`` checks that a file-frame witness is certainly in that region.
    """

    prepared: Any
    quantities: Mapping[str, BracketModel]
    conditions: Mapping[str, BaseModel]
    proof: Mapping[str, Any]
    tools: Any = None

    def bracket(self, name: str) -> tuple[float, float]:
        b = self.quantities[name]
        return unnum(b.lower), unnum(b.upper)


@dataclass(frozen=True)
class Derived:
    """A condition's typed result and the findings it reports."""

    model: BaseModel
    findings: tuple[FindingModel, ...] = ()


@dataclass(frozen=True)
class Check:
    """One re-checked item: name, passed, why."""

    name: str
    ok: bool
    message: str = ""
    seconds: float = 0.0


@dataclass(frozen=True)
class Advice:
    """One row of the summary verdict table: what is decided and what would make it hold.

    Attributes
    ----------
    condition : str
        Short name with equation numbers.
    requirement : str
        The inequality decided, e.g. ``"κ > T(δ, ε)"``.
    bracket_label : str
        Name of the bracketed quantity, empty when none.
    bracket : (float, float) or None
    gain_label : str
    gain : float
    hint : str
    """

    condition: str
    requirement: str
    bracket_label: str
    bracket: tuple[float, float] | None
    gain_label: str
    gain: float
    hint: str


def echo(key: str, field: str, recorded, workspace_value) -> Check:
    """The gain a condition records is the workspace's (``<key>:<field>``)."""
    ok = float(recorded) == float(workspace_value)
    return Check(f"{key}:{field}", ok, "" if ok else
                 f"recorded {recorded!r}, the workspace has {workspace_value!r}")


def num(v: float):
    """A float as the certificate writes it (``"inf"``, ``"-inf"`` for infinities)."""
    v = float(v)
    if math.isnan(v):
        raise ArgumentError(f"value: NaN has no certificate form, got {v!r}")
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def unnum(v) -> float:
    """Inverse of :func:`num`."""
    if isinstance(v, str):
        return {"inf": math.inf, "-inf": -math.inf}[v]
    return float(v)


def pair(d) -> tuple[float, float]:
    """``(lower, upper)`` of a DerivedModel or BracketModel."""
    return unnum(d.lower), unnum(d.upper)


def derived(lo, hi, formula: str, inputs) -> DerivedModel:
    return DerivedModel(lower=num(lo), upper=num(hi), formula=formula, inputs=list(inputs))
