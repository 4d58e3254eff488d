"""The moving-target condition's own proof: where F3 holds a critical point of psi, no gain works.

At a critical point ``q*`` of ``psi(., x)`` every law ``u = -mu c grad_q psi`` gives ``u = 0``, so
``d psi/dt = (grad_x J)^T Phi x / J`` there, whatever ``mu`` (issue 18, item 2). If that is
positive and ``(q*, x)`` lies in F3 (eq 26) with ``x`` in the target region, then no ``mu``
makes psi decrease on all of F3: ``log10 mu_min = +inf`` for every law, a proved refutation.

:func:`prove` (the condition's ``PROVER``, called by ``certify`` after the navigation prover,
whose record it reads) takes the navigation record's numerical critical points (floats, a
witness only) and tries to prove one: Krawczyk's test on ``F = kappa J grad psi`` shows a
unique zero ``q*`` in a small box ``Q`` at a float target point ``x`` (the navigation package's
machinery, :mod:`canav_verify.navigation.minimum_witness`), and float-interval enclosures on ``Q`` show
``beta'_ij >= epsilon`` for every pair, ``J >= delta`` (so ``Q`` misses F_d, F0, F1, F2 and dF')
and ``(grad_x J)^T Phi x > 0`` (``Phi`` and the frame offset enclosed one ulp outward around
their doubles); ``x`` is checked in the target disc exactly. The checker re-proves the recorded
box in arb (:mod:`canav_verify.checker.moving_replay`).

It also summarises the navigation record's saddle leaves (count, total volume, bounding box):
the boxes where NF needed its saddle claim, i.e. where critical points of psi may lie, and
bounds the condition on F3 minus those boxes (:mod:`.moving_off_saddle`).

This module imports the bound engine's interval arithmetic; the checker never imports it (the
condition names it by a string, :data:`~.moving_target.PROVER`).
"""

from __future__ import annotations

import base64
import dataclasses
import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from canav_verify.certificates.conditions.law_ray import prove_law_ray
from canav_verify.certificates.conditions.law_witness import search_laws
from canav_verify.certificates.conditions.moving_off_saddle import KEY as OFF_SADDLE_KEY
from canav_verify.certificates.conditions.moving_off_saddle import off_saddle
from canav_verify.certificates.conditions.moving_target import J_floor
from canav_verify.certificates.conditions.noise_goal import is_noise
from canav_verify.navigation.evaluators import ClaimEvaluators
from canav_verify.navigation.krawczyk import krawczyk_contains
from canav_verify.navigation.minimum_witness import (
    interval_pieces,
    inv0,
    jacobian_and_curvature,
    krawczyk_centre,
    lower_end,
    scalar_interval,
    sel0,
    upper_end,
)
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import SADDLES, UNDECIDED, NavigationTree

__all__ = ["MovingWitness", "in_target_disc", "prove", "saddle_summary"]

MAX_TRIED = 8
"""Numerical critical points tried (largest ``(grad_x J)^T Phi x / J`` first)."""
SIZES = (1e-9, 1e-7, 1e-5)
"""Relative half-widths of the Krawczyk boxes tried."""


@dataclass(frozen=True)
class MovingWitness:
    """What :func:`prove` returns (reaches ``derive`` as ``ctx.own``).

    Attributes
    ----------
    witness : dict or None
        The proved critical point (see :func:`prove`), None when none was proved.
    tried : int
        Numerical critical points with ``(grad_x J)^T Phi x > 0`` tried.
    candidates : int
        Numerical critical points the navigation record lists.
    saddle : dict or None
        :func:`saddle_summary` of the navigation record.
    evidence : dict or None
        The numerical evidence: ``candidates``, ``in_F3`` (with the target in its region),
        ``moving_away`` (those with ``(grad_x J)^T Phi x > 0``), ``tried`` and
        ``largest_psi_dot`` (floats, never a proof).
    proofs : dict
        Empty (the witness is re-proved from its own record).
    off_saddle : dict or None
        The condition on F3 minus the navigation record's saddle and undecided leaves
        (:func:`.moving_off_saddle.off_saddle`): ``summary``, ``witness`` (model frame point).
    records : dict
        ``{moving_off_saddle.KEY: record}`` for the certificate's ``proof`` section.
    law_points : dict
        Each law's best point of F3 from its own witness search (file frame, or None;
        :mod:`.law_witness`); empty when a critical point was proved.
    law_ray : dict or None
        issue 16: the proof that the scheduled and paper laws' required gain is
        unbounded on F3 (:func:`.law_ray.prove_law_ray`), None when none was proved.
    """

    witness: dict | None
    tried: int
    candidates: int
    saddle: dict | None
    evidence: dict | None = None
    proofs: dict = field(default_factory=dict)
    off_saddle: dict | None = None
    records: dict = field(default_factory=dict)
    law_points: dict = field(default_factory=dict)
    law_ray: dict | None = None


def _b64(a) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f8").tobytes()).decode()


def in_target_disc(prepared, x_model) -> bool:
    """``x`` (model frame, floats) lies in the workspace file's target disc, exactly."""
    reg = prepared.workspace.target.region
    c = [Fraction(float(v)) for v in prepared.center]
    d = [Fraction(float(x_model[k])) + c[k] - Fraction(float(reg.center[k])) for k in range(2)]
    return d[0] ** 2 + d[1] ** 2 <= Fraction(float(reg.radius)) ** 2


def _enclose(v: float):
    """An interval around the double ``v`` that contains the decimal ``repr(v)`` the model
    uses (one ulp each side)."""
    return scalar_interval(math.nextafter(v, -math.inf), math.nextafter(v, math.inf))


def _phi_x(prepared, x):
    """``Phi (x + offset)`` enclosed (the frame of eq 3), ``x`` a float point."""
    Phi = prepared.workspace.target.Phi
    off = prepared.dynamics_offset
    xt = [scalar_interval(float(x[k]), float(x[k])) + _enclose(float(off[k])) for k in range(2)]
    return [_enclose(float(Phi[r][0])) * xt[0] + _enclose(float(Phi[r][1])) * xt[1]
            for r in range(2)]


def _numerical(prepared, ev, q, x):
    """Float ``(J, beta'_k..., N = (grad_x J)^T Phi x)`` at a point (for ordering only)."""
    L = ev.layout
    V = ev.pieces_at(np.concatenate([q, x])[None, :])
    Phi = np.asarray(prepared.workspace.target.Phi, dtype=float)
    px = Phi @ (np.asarray(x) + np.asarray(prepared.dynamics_offset, dtype=float))
    N = float(V[L.gxJ[0]][0] * px[0] + V[L.gxJ[1]][0] * px[1])
    return float(V[L.J][0]), [float(V[i][0]) for i in L.beta], N


def _prove_one(prepared, ev, kappa, q, x, *, delta, epsilon):
    L = ev.layout
    P = len(L.beta)

    centre = krawczyk_centre(ev, kappa, q, x)
    if centre is None:
        return None
    _, Fy, Y = centre
    px = _phi_x(prepared, x)
    for rel in SIZES:
        r = rel * (1.0 + np.abs(q).max())
        qlo, qhi = q - r, q + r
        V, _ = interval_pieces(ev, qlo, qhi, x)
        if not all(lower_end(V[L.beta[k]]) >= epsilon for k in range(P)):
            continue
        if not lower_end(V[L.J]) >= delta:
            continue
        N = V[L.gxJ[0]] * px[0] + V[L.gxJ[1]] * px[1]
        if not lower_end(N) > 0:
            continue
        jac, _ = jacobian_and_curvature(L, V, float(kappa), sel0, inv0)
        if not krawczyk_contains(Fy, jac, Y, q, qlo, qhi, scalar_interval, lower_end, upper_end):
            continue
        Jhi = upper_end(V[L.J])
        return {"x": [float(v).hex() for v in x], "q_lo": [float(v).hex() for v in qlo],
                "q_hi": [float(v).hex() for v in qhi], "y": [float(v).hex() for v in q],
                "Y": _b64(Y), "N_lower": lower_end(N), "J_upper": Jhi,
                "psi_dot_lower": float(np.nextafter(lower_end(N) / Jhi / (1 + 1e-15), 0.0))}
    return None


def saddle_summary(prepared, nav_record: dict | None, critical=()) -> dict | None:
    """Count, total volume (m^(2N+2) over (q, x)), share of the root box and bounding box (file
    frame) of the navigation record's saddle leaves, and the same per group of boxes nearest to
    each numerical critical point (``critical``, file frame ``q``); the undecided leaves' count
    and volume; None without a tree."""
    tree_d = (nav_record or {}).get("tree")
    if not tree_d:
        return None
    tree = NavigationTree.from_dict(tree_d)
    lo, hi, _ = tree.boxes()
    claims, vols = tree.claims, np.prod(hi - lo, axis=1)
    near_d = (nav_record.get("near") or {}).get("tree")
    if near_d:  # a split record's NEAR boxes over (a, x): the same volume (the shear's det
        # is 1); their (q, x) bounding boxes q_j in a_j + x
        near = NavigationTree.from_dict(near_d)
        nlo, nhi, _ = near.boxes()
        n = near.dim - 2
        vols = np.concatenate([vols, np.prod(nhi - nlo, axis=1)])
        nlo[:, :n] += np.tile(nlo[:, n:], n // 2)
        nhi[:, :n] += np.tile(nhi[:, n:], n // 2)
        lo, hi = np.concatenate([lo, nlo]), np.concatenate([hi, nhi])
        claims = np.concatenate([claims, near.claims])
    sad = np.isin(claims, SADDLES)  # every form of the saddle claim (c)
    root = float(np.prod(tree.root_hi - tree.root_lo))
    und = claims == UNDECIDED
    out = {"boxes": int(sad.sum()), "volume": 0.0, "fraction": 0.0, "bounding_box": None,
           "groups": [], "undecided_boxes": int(und.sum()),
           "undecided_volume": float(np.sum(vols[und]))}
    if not sad.any():
        return out
    c = np.tile(np.asarray(prepared.center, dtype=float), tree.dim // 2)
    lo, hi = lo[sad] + c, hi[sad] + c
    vols = vols[sad]

    def box(sel):
        return {"lo": lo[sel].min(axis=0).reshape(-1, 2).tolist(),
                "hi": hi[sel].max(axis=0).reshape(-1, 2).tolist()}

    vol = float(vols.sum())
    out.update(volume=vol, fraction=vol / root if root > 0 else math.nan,
               bounding_box=box(np.ones(lo.shape[0], dtype=bool)))
    n = tree.dim - 2
    pts = np.array([np.asarray(cp["q"], dtype=float).ravel() for cp in critical
                    if np.asarray(cp["q"]).size == n]).reshape(-1, n)
    if pts.shape[0]:
        mid = (lo[:, :n] + hi[:, :n]) / 2
        near = np.argmin(np.linalg.norm(mid[:, None, :] - pts[None], axis=2), axis=1)
        for k in np.unique(near):
            sel = near == k
            out["groups"].append({"near_critical_point": pts[k].reshape(-1, 2).tolist(),
                                  "boxes": int(sel.sum()), "volume": float(vols[sel].sum()),
                                  **box(sel)})
    return out


def _off_saddle(prepared, nav_record, brackets, *, delta, epsilon, seed):
    """:func:`.moving_off_saddle.off_saddle` with the proved ``inf_grad_J`` as the floor of
    ``||grad J||`` on F3 (0 without it); ``(off_saddle, records)``; ``(None, {})`` for eq 51
    (the communication-noise receiver), whose J is not C1."""
    if not (nav_record or {}).get("tree") or is_noise(prepared):
        return None, {}  # eq 51's J is not C1 (kinks): R and the mean-value form need grad J
    g = float((brackets or {}).get("inf_grad_J", (0.0, 0.0))[0])
    g = g if math.isfinite(g) and g > 0 else 0.0
    out = off_saddle(prepared, nav_record, j_floor=J_floor(prepared, delta), grad_floor=g,
                     delta=delta, epsilon=epsilon, seed=seed)
    if out is None:
        return None, {}
    record, summary, point = out
    record["grad_floor"] = g
    return {"summary": summary, "witness": point}, {OFF_SADDLE_KEY: record}


def prove(prepared, *, delta, epsilon, budget_s, seed, records=None, brackets=None,
          r0_witness=None) -> MovingWitness:
    """The moving-target condition's PROVER (see the module).

    Parameters
    ----------
    prepared : Prepared
    delta, epsilon : float
    budget_s : float
        Unused (the proof is a few interval evaluations per candidate).
    seed : int
        The seed of each law's witness search (:mod:`.law_witness`).
    records : dict, optional
        The records of the provers before this one (``records["navigation"]``).
    brackets : dict, optional
        ``name -> (lower, upper)`` of the engine's brackets (``inf_grad_J`` for the condition
        off the saddle boxes).
    r0_witness : dict, optional
        ``sup_moving_target_R0``'s witness (model frame, by coordinate name): a start of each
        law's witness search.

    Returns
    -------
    MovingWitness
    """
    ws = prepared.workspace
    if all(float(v) == 0.0 for row in ws.target.Phi for v in row):
        return MovingWitness(None, 0, 0, None)
    out = _prove(prepared, delta=delta, epsilon=epsilon, seed=seed, records=records,
                 brackets=brackets)
    if out.witness is not None:
        return out  # every law's log10 mu_min is [+inf, +inf]: no witness search needed
    nav = (records or {}).get("navigation")
    crit = tuple(getattr(getattr(nav, "result", nav), "critical_points", ()) or ())
    return dataclasses.replace(out, law_points=search_laws(
        prepared, delta=delta, epsilon=epsilon, seed=seed,
        starts=_law_starts(prepared, r0_witness, crit)),
        law_ray=prove_law_ray(prepared, epsilon=epsilon))


def _law_starts(prepared, r0_witness, crit) -> list:
    """R0's witness and the navigation record's numerical critical points of psi (where R is
    unbounded), model frame, in F3's coordinate order."""
    n = prepared.model.N
    names = [f"q{i}{a}" for i in range(n) for a in "xy"] + ["xx", "xy"]
    out = []
    if r0_witness is not None and all(k in r0_witness for k in names):
        out.append(np.array([float(r0_witness[k]) for k in names]))
    for c in crit:
        q = prepared.to_centred(np.asarray(c["q"], dtype=float)).ravel()
        x = prepared.to_centred(np.asarray(c["x"], dtype=float)).ravel()
        out.append(np.concatenate([q, x]))
    return out


def _prove(prepared, *, delta, epsilon, seed, records, brackets) -> MovingWitness:
    """The critical-point proof and the saddle summaries of :func:`prove`."""
    ws = prepared.workspace
    nav = (records or {}).get("navigation")
    nav = getattr(nav, "result", nav)  # the navigation prover's CertificateRecord
    crit = tuple(getattr(nav, "critical_points", ()) or ())
    saddle = saddle_summary(prepared, getattr(nav, "record", None), crit)
    off, recs = _off_saddle(prepared, getattr(nav, "record", None), brackets,
                            delta=float(delta), epsilon=float(epsilon), seed=seed)
    if not crit:
        return MovingWitness(None, 0, 0, saddle, off_saddle=off, records=recs)
    kappa = float(ws.navigation.kappa)
    ev = ClaimEvaluators(navigation_region(prepared, delta=float(delta)))
    ranked, in_f3, best = [], 0, -math.inf
    for c in crit:
        q = prepared.to_centred(np.asarray(c["q"], dtype=float)).ravel()
        x = prepared.to_centred(np.asarray(c["x"], dtype=float))
        if not in_target_disc(prepared, x):
            continue
        J, betas, N = _numerical(prepared, ev, q, x)
        if J >= delta and min(betas) >= epsilon:
            in_f3 += 1
            best = max(best, N / J)
            if N > 0:
                ranked.append((-N / J, q, x, c))
    ranked.sort(key=lambda t: t[0])
    evidence = {"candidates": len(crit), "in_F3": in_f3, "moving_away": len(ranked),
                "tried": 0, "largest_psi_dot": best if math.isfinite(best) else None}
    for k, (_, q, x, c) in enumerate(ranked[:MAX_TRIED]):
        w = _prove_one(prepared, ev, kappa, q, x, delta=float(delta), epsilon=float(epsilon))
        evidence["tried"] = k + 1
        if w is not None:
            w.update(file={"q": c["q"], "x": c["x"]}, index=int(c.get("index", -1)))
            return MovingWitness(w, k + 1, len(crit), saddle, evidence, off_saddle=off,
                                 records=recs)
    return MovingWitness(None, evidence["tried"], len(crit), saddle, evidence, off_saddle=off,
                         records=recs)
