"""The valid-workspace assumptions (Section III-A) and Lemma 5's workspace assumptions.

A condition with its own proof record: :func:`canav_verify.certificates.assumptions.check_validity`
(engine side, named by :data:`PROVER`) decides every assumption, by a closed form, an emptiness
proof with its tree (``proof["validity:..."]``) or a witness with the name of its region; the
checker replays the trees and re-checks the witnesses with its own machinery.
"""

from __future__ import annotations

from canav_verify.certificates.conditions._base import Advice, Check, Context, Derived
from canav_verify.certificates.schema import FindingModel, ValidityEntry, ValidityModel
from canav_verify.certificates.verdicts import FAILS, HOLDS, combine

KEY = "validity"
TITLE = "Valid workspace (Sec. III-A)"
MODEL = ValidityModel
PROVER = "canav_verify.certificates.assumptions:check_validity"
"""``module:function`` of the engine-side prover, ``f(prepared, *, delta, epsilon, budget_s,
seed) -> record`` with ``record.proofs`` (name -> (result, region)) for the certificate."""
WEIGHT = 2.0
"""Share of the time budget of the prover (against the quantities' weights)."""
PREFIX = "validity:"


def quantities(prepared, *, delta, epsilon) -> list:
    """No bracketed quantity: the assumptions are decided by the prover."""
    return []


def _witness(prepared, w):
    """A model-frame witness (symbol name -> value) in the file's frame."""
    if w is None:
        return None
    vals = {str(k): float(v) for k, v in dict(w).items()}
    c = prepared.center
    q = [[vals[f"q{i}x"] + c[0], vals[f"q{i}y"] + c[1]] for i in range(prepared.model.N)
         if f"q{i}x" in vals]
    x = [vals["xx"] + c[0], vals["xy"] + c[1]] if "xx" in vals else None
    return {"q": q, "x": x}


def derive(ctx: Context) -> Derived:
    """The entries of the prover's record, in the file's frame, and their findings."""
    entries = {}
    for name, e in ctx.own.entries.items():
        entries[name] = ValidityEntry(
            statement=e["statement"], verdict=e["verdict"], method=e["method"],
            detail=e.get("detail", ""), witness=_witness(ctx.prepared, e.get("witness")),
            witness_region=e.get("witness_region"))
    model = ValidityModel(entries=entries, verdict=combine(e.verdict for e in entries.values()))
    return Derived(model, findings(ctx, model))


def findings(ctx, model: ValidityModel) -> tuple[FindingModel, ...]:
    """Every assumption that fails as printed, with its witness."""
    return tuple(FindingModel(kind="assumption-fails",
                              text=f"valid-workspace assumption '{name}' fails as printed: "
                                   f"{e.detail}", witness=e.witness, quantities=[])
                 for name, e in model.entries.items()
                 if e.verdict == FAILS and e.witness is not None)


def recheck(ctx, model: ValidityModel) -> list[Check]:
    """Every emptiness tree replayed, every witness in its region, the verdict re-derived."""
    out = [ctx.tools.replay_empty(name, tree) for name, tree in ctx.proof.items()
           if name.startswith(PREFIX)]
    for name, e in model.entries.items():
        if e.verdict == HOLDS:  # every emptiness proof the verdict needs is present (and replayed)
            missing = [r for r in ctx.tools.required_emptiness(name) if r not in ctx.proof]
            out.append(Check(f"{PREFIX}{name}:proofs", not missing,
                             f"holds without the emptiness proof(s) {missing}" if missing else
                             "every emptiness proof it needs is present"))
        if e.witness is not None:
            out.append(ctx.tools.witness_in(f"{PREFIX}{name}:witness", e.witness_region,
                                            e.witness))
    v = combine(e.verdict for e in model.entries.values())
    out.append(Check("validity:verdict", v == model.verdict,
                     f"recorded {model.verdict}, re-derived {v}"))
    return out


def advice(model: ValidityModel, quantities, fmt, *, n_robots: int, epsilon: float) -> Advice:
    """Which assumptions fail or are undecided."""
    v = model.verdict
    entries = model.entries
    failing = [n for n, e in entries.items() if e.verdict == "fails"]
    open_ = [n for n, e in entries.items() if e.verdict == "inconclusive"]
    if v == "holds":
        hint = f"holds: all {len(entries)} assumptions decided"
    elif failing:
        hint = (f"fails: {', '.join(failing)} (witnesses in the findings); a different layout, "
                "smaller ε or d_ij closer to r_i + r_j would be needed")
        if open_:
            hint += f"; undecided: {', '.join(open_)}"
    else:
        hint = f"inconclusive: undecided {', '.join(open_)}; raise the budget"
    return Advice(TITLE, "assumptions 1-3, Lemma 5's", "", None, "ε", epsilon, hint)
