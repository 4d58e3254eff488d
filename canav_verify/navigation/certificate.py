"""The prover hook of ``certificates.conditions.navigation`` (engine side: imports the search)."""

from __future__ import annotations

from dataclasses import dataclass, field

from canav_verify.navigation.kappa import find_kappa as find_kappa_bracket
from canav_verify.navigation.prover import prove_navigation
from canav_verify.navigation.search import START

__all__ = ["NF_WORKERS", "CertificateRecord", "prove_for_certificate"]

NF_WORKERS = 2 if START == "fork" else 1
"""Processes of certify's NF proof (issue 14: paper-fig3 within 10 minutes on 2 cores). The box
budget decides the record, so it is the same for any number; spawned processes (no fork) would
need the caller's ``__main__`` guard, so they are only used when asked for."""


@dataclass(frozen=True)
class CertificateRecord:
    """What :func:`prove_for_certificate` gives ``certify``: the result and its proof record.

    Attributes
    ----------
    result : NavigationResult
    kappa_bracket : KappaBracket or None
    proofs : dict
        Bisection trees for the generic replay (none: NF has its own record).
    records : dict
        ``{"navigation": result.record}``, written to ``certificate["proof"]`` as is.
    """

    result: object
    kappa_bracket: object = None
    proofs: dict = field(default_factory=dict)
    records: dict = field(default_factory=dict)


def prove_for_certificate(prepared, *, delta, epsilon, budget_s, seed, find_kappa=None,
                          max_boxes=None, progress=None,
                          workers: int | None = None) -> CertificateRecord:
    """NF at the workspace's kappa, with ``certification.navigation_*`` budgets.

    ``budget_s`` (certify's share) is ignored in favour of ``navigation_budget_s``, a safety cap:
    the box budget ``navigation_max_boxes`` (or ``max_boxes``) decides. ``find_kappa = (lo, hi)``
    also brackets the smallest certified kappa in that range. ``workers`` processes share the
    NF proof's batches (:func:`.prover.prove_navigation`; the record is the same for any number,
    the box budget binding at a batch's end); None: :data:`NF_WORKERS`.
    """
    if workers is None:
        workers = NF_WORKERS
    ws = prepared.workspace
    c = ws.certification
    if max_boxes is not None:
        c = c.model_copy(update={"navigation_max_boxes": int(max_boxes)})
    result = prove_navigation(prepared, kappa=ws.navigation.kappa, delta=delta,
                              max_boxes=c.navigation_max_boxes,
                              budget_s=c.navigation_budget_s, seed=seed, progress=progress,
                              workers=workers)  # near automatic: FAR and NEAR for a team
    kb = None
    if find_kappa is not None:
        lo, hi = find_kappa
        kb = find_kappa_bracket(prepared, delta=delta, kappa_lo=lo, kappa_hi=hi,
                                max_boxes=c.navigation_max_boxes,
                                budget_s=c.navigation_budget_s, seed=seed)
    return CertificateRecord(result, kb, {}, {"navigation": result.record})
