"""Cross-check of a certificate's moving-target condition by simulation (issue 18, item 4).

``conditions.moving_target`` certifies, per law ``u = -mu c grad_q psi``, a sound upper side
``log10 mu_cert`` of ``log10 mu_min``: for ``mu >= mu_cert`` (uncapped), ``d psi/dt < 0`` on F3
(eq 26) while the target is in its region and moves as ``x_dot = Phi x`` (eq 3 without noise).
This check simulates the chosen law at ``mu_cert`` in that setting (perfect estimate, no target
noise) from starts spread through F'. The speed is capped (``simulation.v_max``, else
:data:`DEFAULT_V_MAX`; the paper's law is never capped) only so that RK4 does not jump across
psi's singularity at ``J = 0``; the condition is about the uncapped law, so the samples where
the cap binds are left out (and counted). The check looks, at every other sample
``t_k = k dt`` where the configuration is in F3 and the target in its region, at

* **pointwise** ``d psi/dt = grad_q psi . u + grad_x psi . Phi x`` at the visited state (the
  generated evaluators; ``grad psi = grad phi / (phi (1 - w))``, :mod:`.control`): the certified
  inequality itself, sampled. A value above float round-off contradicts the certificate.
* **along the trajectory** the increase ``psi(t_{k+1}) - psi(t_k)`` over each sample interval
  whose two ends are in F3 with the target in its region. It splits into the increment of a
  reference solution from the same state over the same interval (RK4 with 8 substeps, whose
  own error is estimated against 4 substeps, Richardson: ``|psi_8 - psi_4| / 15``), which is
  negative where ``d psi/dt < 0`` along the exact path (the reference is uncapped), and the integrator's local error seen
  through psi, ``psi(q_{k+1}) - psi_8``. So the largest violation found is bounded by the
  integrator's share (reported); a reference increment above its error estimate contradicts
  the certificate. The target input is the sampled path both integrators read (exact nodes
  ``x(k dt)`` joined linearly, :mod:`.target`).

Tracking: the same starts and target paths at ``mu_cert / 100`` (``log10 mu - 2``), and the
time each run spends outside ``J < delta``, against the certified gain's. This is sampling:
it can refute the certificate, never prove it.

``region="off_saddle"`` checks ``conditions.moving_target.off_saddle`` instead (issue 18, item
2): its gain, and only the samples outside the navigation record's saddle and undecided leaf
boxes (closed boxes; for a team also ``J >= delta``, the navigation record's region).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.navigation.record import SADDLES, UNDECIDED, NavigationTree
from canav_verify.simulate.control import ControlLaw, law_velocity
from canav_verify.simulate.fixed_step import _step
from canav_verify.simulate.metrics import MetricAccumulator, _num
from canav_verify.simulate.montecarlo import monte_carlo
from canav_verify.simulate.starts import sample_starts
from canav_verify.simulate.system import build_system
from canav_verify.workspace import Workspace

__all__ = ["Decrease", "MovingCheck", "Tracking", "excluded_boxes", "moving_check",
           "moving_target_of"]

LAWS = ("psi", "scheduled", "paper")
REGIONS = ("F3", "off_saddle")
ROUNDOFF = 1e-9
"""Relative float tolerance of the pointwise ``d psi/dt`` (of the sum of its two terms'
magnitudes): a larger positive value is a contradiction."""
REF_SUBSTEPS = (4, 8)
"""RK4 substeps of the reference solution over one sample interval (coarse, fine)."""
DEFAULT_V_MAX = 5.0
"""Speed cap (m/s) of the simulated law when ``simulation.v_max`` is not set: psi's speed is
unbounded at ``J = 0`` (inside F_d), where an uncapped RK4 step jumps across the ring of minima
and far back into F3. Samples where the cap binds are left out of the decrease test."""
SLOWER = 2.0
"""The tracking comparison runs at ``log10 mu_cert - SLOWER`` (a hundred times smaller)."""


def _float(v, name: str) -> float:
    if isinstance(v, str) and v in ("inf", "-inf"):
        return math.inf if v == "inf" else -math.inf
    if isinstance(v, bool) or not isinstance(v, int | float) or math.isnan(v):
        raise ArgumentError(f"{name}: must be a number or 'inf'/'-inf', got {v!r}")
    return float(v)


def moving_target_of(certificate: dict) -> dict | None:
    """``certificate["conditions"]["moving_target"]`` of a moving target, else None."""
    mt = (certificate.get("conditions") or {}).get("moving_target")
    if not isinstance(mt, dict) or mt.get("static", True):
        return None
    return mt


@dataclass(frozen=True)
class Decrease:
    """``d psi/dt < 0`` along the runs at one gain, at the samples in F3 with the target in its
    region (see the module).

    Attributes
    ----------
    samples : int
        Samples in F3 with the target in its region where the speed cap does not bind.
    capped : int
        Samples in F3 with the target in its region where it binds (left out: the condition is
        for the uncapped law).
    max_psi_dot : float
        Largest pointwise ``d psi/dt`` (1/s) at those samples (``-inf`` without samples).
    max_psi_dot_at : dict or None
        ``run``, ``t`` and the configuration of that sample.
    intervals : int
        Sample intervals with both ends in F3 and the target in its region (and a reference
        solution that stayed in F').
    max_rate : float
        Largest ``(psi(t_{k+1}) - psi(t_k)) / dt`` over them (1/s): its positive part is the
        largest violation found along the trajectories.
    max_integrator_share : float
        Largest ``|psi(q_{k+1}) - psi_8| / dt`` (1/s): the integrator's error seen through psi,
        which bounds a violation that the reference does not show.
    max_local_error : float
        Largest ``||q_{k+1} - q_8||`` (m): the integrator's local error over one interval.
    max_reference_rate : float
        Largest ``(psi_8 - psi(t_k)) / dt`` (1/s), expected negative.
    reference_error : float
        Largest Richardson estimate ``|psi_8 - psi_4| / (15 dt)`` of the reference's error (1/s).
    contradictions : int
        Samples with ``d psi/dt`` above round-off plus intervals whose reference increment
        exceeds its error estimate.
    """

    samples: int
    capped: int
    max_psi_dot: float
    max_psi_dot_at: dict | None
    intervals: int
    max_rate: float
    max_integrator_share: float
    max_local_error: float
    max_reference_rate: float
    reference_error: float
    contradictions: int

    @property
    def violation(self) -> float:
        """The largest violation of ``d psi/dt < 0`` found along the trajectories (>= 0)."""
        return max(0.0, self.max_rate) if math.isfinite(self.max_rate) else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON types."""
        out = {k: (_num(v) if isinstance(v, float) else v) for k, v in self.__dict__.items()}
        out["violation"] = _num(self.violation)
        return out


@dataclass(frozen=True)
class Tracking:
    """Time each run spent outside ``J < delta`` at one gain (s)."""

    log10_mu: float
    mean: float
    median: float
    max: float
    ended_in_J_below_delta: int
    integration_failed: int = 0

    def to_dict(self) -> dict[str, Any]:
        """JSON types."""
        return {k: (_num(v) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class MovingCheck:
    """Result of :func:`moving_check`."""

    law: str
    certificate_verdict: str
    log10_mu_min: tuple
    log10_mu: float
    certified_gain: bool
    v_max: float | None
    runs: int
    t_final: float
    dt: float
    integrator: str
    integrator_error: str
    decrease: Decrease | None
    tracking: Tracking | None
    tracking_slower: Tracking | None
    region: str = "F3"

    @property
    def contradicts(self) -> bool:
        """``d psi/dt >= 0`` found in F3 at a gain the certificate proves sufficient."""
        return self.certified_gain and self.decrease is not None and (
            self.decrease.contradictions > 0)

    @property
    def degraded(self) -> bool | None:
        """The hundred times smaller gain spends more time outside ``J < delta`` (None when
        nothing was simulated)."""
        if self.tracking is None:
            return None
        return self.tracking_slower.mean > self.tracking.mean

    def to_dict(self) -> dict[str, Any]:
        """JSON types."""
        return {"check": "moving-target", "region": self.region, "law": self.law,
                "certificate_verdict": self.certificate_verdict,
                "log10_mu_min": [_num(v) for v in self.log10_mu_min],
                "log10_mu": self.log10_mu, "certified_gain": self.certified_gain,
                "v_max": self.v_max,
                "runs": self.runs, "t_final": _num(self.t_final), "dt": _num(self.dt),
                "integrator": self.integrator, "integrator_error": self.integrator_error,
                "decrease": None if self.decrease is None else self.decrease.to_dict(),
                "tracking": None if self.tracking is None else self.tracking.to_dict(),
                "tracking_mu_over_100": None if self.tracking_slower is None
                else self.tracking_slower.to_dict(),
                "degraded": self.degraded, "contradicts": self.contradicts}

    def lines(self) -> list[str]:
        """A compact table for the command line."""
        d, a, b = self.decrease, self.tracking, self.tracking_slower
        lo, hi = self.log10_mu_min
        head = "moving target" if self.region == "F3" else (
            "moving target off NF's saddle boxes")
        if d is None:
            return [f"{head}, law {self.law}: certificate {self.certificate_verdict}, "
                    f"log10 mu_min in [{_g(lo)}, {_g(hi)}]: no finite certified gain, nothing "
                    "to cross-check (not simulated)"]
        gain = ("the certified gain (sound side of log10 mu_min)" if math.isfinite(hi) else
                "the law's gain (every mu > 0 is certified)")
        rows = [
            ("samples in F3, target in region" if self.region == "F3" else
             "samples off the saddle boxes", f"{d.samples} ({d.intervals} intervals; "
                                                f"{d.capped} more where the cap binds)"),
            ("largest d psi/dt (pointwise)", f"{_g(d.max_psi_dot)} 1/s"),
            ("largest violation (along runs)", f"{_g(d.violation)} 1/s (largest rate "
                                               f"{_g(d.max_rate)} 1/s)"),
            ("integrator's share, bound", f"{_g(d.max_integrator_share)} 1/s (local error <= "
                                          f"{_g(d.max_local_error)} m)"),
            ("reference increment rate", f"{_g(d.max_reference_rate)} 1/s (its error "
                                         f"{_g(d.reference_error)} 1/s)"),
            ("time outside J < delta", f"mean {_g(a.mean)} s, max {_g(a.max)} s at log10 mu = "
                                       f"{a.log10_mu:.4g}"),
            ("  at mu / 100", f"mean {_g(b.mean)} s, max {_g(b.max)} s at log10 mu = "
                              f"{b.log10_mu:.4g}"),
            ("integration failed", f"{a.integration_failed} / {self.runs} at mu, "
                                   f"{b.integration_failed} / {self.runs} at mu / 100"),
        ]
        w = max(len(k) for k, _ in rows)
        out = [f"{head}, law {self.law}: certificate {self.certificate_verdict}, log10 "
               f"mu_min in [{_g(lo)}, {_g(hi)}]; simulated at log10 mu = {self.log10_mu:.6g}, "
               f"{gain}",
               f"  {self.runs} run(s), {self.integrator}, dt = {self.dt:g} s, t_final = "
               f"{self.t_final:g} s, speed cap "
               f"{'none' if self.v_max is None else f'{self.v_max:g} m/s'}; "
               f"{self.integrator_error}"]
        out += [f"  {k:<{w}}  {v}" for k, v in rows]
        out.append(f"  tracking at mu / 100: {'degraded' if self.degraded else 'NOT degraded'}")
        if self.contradicts:
            at = d.max_psi_dot_at or {}
            out.append(f"CONTRADICTION: d psi/dt >= 0 in F3 at the certified gain ({d.contradictions}"
                       f" sample(s)/interval(s)); largest at run {at.get('run')}, t = "
                       f"{at.get('t')} s")
        return out


def _g(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.3g}"


def _noise_free(ws: Workspace) -> Workspace:
    d = ws.to_dict()
    d["target"] = {**d["target"], "Q": [[0.0, 0.0], [0.0, 0.0]]}
    d["simulation"] = {**d["simulation"], "estimate": "perfect"}
    return Workspace.from_dict(d)


def _psi_parts(system, law, q, x):
    """``psi``, pointwise ``d psi/dt``, the magnitude of its terms and whether the speed cap
    binds, at (q, x) (model frame)."""
    res = system.log_phi(q, x)
    k = system.kappa
    t = res.log_beta - k * res.log_J
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        s = -res.log_phi + np.logaddexp(0.0, -t)  # grad psi = grad phi / (phi (1 - w))
        u, _, _, _ = law_velocity(law, res, k)
        binds = np.zeros(q.shape[0], dtype=bool)
        if law.v_max is not None and law.kind != "paper":
            _, ls, _, _ = law_velocity(replace(law, v_max=None), res, k)
            binds = ls > math.log(law.v_max)
        xdot = (x + system.dynamics_offset) @ np.asarray(system.workspace.target.Phi).T
        a = np.exp(res.log_grad_q_norm + s) * np.sum(res.grad_q_dir * u, axis=1)
        b = np.exp(res.log_grad_x_norm + s) * np.sum(res.grad_x_dir * xdot, axis=1)
        psi = res.log_J - res.log_beta / k
    return psi, a + b, np.abs(a) + np.abs(b), binds


def _mask(system, q, x, *, delta, epsilon, center, radius):
    """In F3 (eq 26: not in F_d, every ``beta'_ij >= epsilon``) with the target in its region."""
    out = system.aux(q, x)
    J, beta = out["J"], out["beta_terms"]
    with np.errstate(invalid="ignore"):
        g = MetricAccumulator(system, q.shape[0], delta=delta).fd_margin(J, beta)
        xf = system.from_model(x)
        reg = np.hypot(xf[:, 0] - center[0], xf[:, 1] - center[1]) <= radius
        ok = (g <= 0) & np.all(beta >= epsilon, axis=1) & reg
    return ok & np.all(np.isfinite(q), axis=1), J


def excluded_boxes(certificate: dict, near: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` (model frame, (n, 2N+2)) of the navigation record's saddle and undecided
    leaves: the boxes ``conditions.moving_target.off_saddle`` leaves out. ``near``: those of
    the NEAR tree of a split record, boxes over ``(a, x)``, ``a_j = q_j - x`` (none without
    one)."""
    nav = (certificate.get("proof") or {}).get("navigation") or {}
    tree_d = nav.get("tree")
    if not tree_d:
        raise ArgumentError("certificate.proof.navigation: no navigation record to read the "
                            "saddle boxes from")
    if near:
        tree_d = (nav.get("near") or {}).get("tree")
        if not tree_d:
            n = NavigationTree.from_dict(nav["tree"]).dim
            return np.zeros((0, n)), np.zeros((0, n))
    tree = NavigationTree.from_dict(tree_d)
    lo, hi, _ = tree.boxes()
    out = np.isin(tree.claims, (*SADDLES, UNDECIDED))
    return lo[out], hi[out]


def _in_boxes(Z, boxes, chunk: int = 4096) -> np.ndarray:
    """Points ``Z`` (n, d) in any of the closed ``boxes``."""
    lo, hi = boxes
    hit = np.zeros(Z.shape[0], dtype=bool)
    for a in range(0, lo.shape[0], chunk):
        bl, bh = lo[a:a + chunk], hi[a:a + chunk]
        for b in range(0, Z.shape[0], 2048):
            z = Z[b:b + 2048, None, :]
            hit[b:b + 2048] |= np.any(np.all((z >= bl[None]) & (z <= bh[None]), axis=2), axis=1)
    return hit


def _decrease(system, law, tq, tx, dt, *, delta, epsilon, center, radius,
              excluded=None) -> Decrease:
    """:class:`Decrease` from model-frame trajectories ``tq`` (runs, T, 2N), ``tx`` (runs, T, 2);
    ``excluded``: ``(FAR, NEAR)`` boxes (model frame, NEAR's over ``(q - x, x)``,
    :func:`excluded_boxes`) whose samples are left out, with ``J < delta`` (see the module)."""
    R, T, n = tq.shape
    Q, X = tq.reshape(-1, n), tx.reshape(-1, 2)
    fin = np.all(np.isfinite(Q), axis=1)
    ok = np.zeros(Q.shape[0], dtype=bool)
    psi = np.full(Q.shape[0], np.nan)
    dot = np.full(Q.shape[0], np.nan)
    mag = np.zeros(Q.shape[0])
    binds = np.zeros(Q.shape[0], dtype=bool)
    if fin.any():
        ok[fin], J = _mask(system, Q[fin], X[fin], delta=delta, epsilon=epsilon, center=center,
                           radius=radius)
        if excluded is not None:  # FAR's boxes over (q, x), NEAR's over (q - x, x)
            Z = np.concatenate([Q[fin], X[fin]], axis=1)
            A = np.concatenate([Q[fin] - np.tile(X[fin], Q.shape[1] // 2), X[fin]], axis=1)
            ok[fin] &= (J >= delta) & ~_in_boxes(Z, excluded[0]) & ~_in_boxes(A, excluded[1])
        psi[fin], dot[fin], mag[fin], binds[fin] = _psi_parts(system, law, Q[fin], X[fin])
    ok &= np.isfinite(dot)
    capped = int(np.sum(ok & binds))
    ok &= ~binds  # the condition is for the uncapped law: where the cap binds it says nothing
    bad_pt = ok & (dot > ROUNDOFF * mag)
    at = None
    if ok.any():
        i = int(np.flatnonzero(ok)[np.argmax(dot[ok])])
        r, k = divmod(i, T)
        at = {"run": r, "t": k * dt, "q": system.from_model(Q[i].reshape(-1, 2)).tolist(),
              "x": system.from_model(X[i]).tolist()}
    ok2, psi2 = ok.reshape(R, T), psi.reshape(R, T)
    both = ok2[:, :-1] & ok2[:, 1:]
    rr, kk = np.nonzero(both)
    rate = share = lerr = ref = referr = np.zeros(0)
    bad_ref = 0
    if rr.size:
        q0, xa, xb = tq[rr, kk], tx[rr, kk], tx[rr, kk + 1]
        free = replace(law, v_max=None)  # the certified, uncapped law
        refs = {m: _step(system, free, q0, xa, xb, None, dt, m)[0] for m in REF_SUBSTEPS}
        good = np.all(np.isfinite(refs[REF_SUBSTEPS[0]]), axis=1) & np.all(
            np.isfinite(refs[REF_SUBSTEPS[1]]), axis=1)
        rr, kk, q0, xb = rr[good], kk[good], q0[good], xb[good]
        coarse, fine = refs[REF_SUBSTEPS[0]][good], refs[REF_SUBSTEPS[1]][good]
        p0, p1 = psi2[rr, kk], psi2[rr, kk + 1]
        p4 = _psi_parts(system, law, coarse, xb)[0]
        p8 = _psi_parts(system, law, fine, xb)[0]
        rate = (p1 - p0) / dt
        share = np.abs(p1 - p8) / dt
        lerr = np.linalg.norm(tq[rr, kk + 1] - fine, axis=1)
        ref = (p8 - p0) / dt
        referr = np.abs(p8 - p4) / 15.0 / dt
        slack = ROUNDOFF * (1.0 + np.abs(p0)) / dt
        bad_ref = int(np.sum(ref > referr + slack))

    def mx(v):
        return float(np.max(v)) if v.size else -math.inf

    return Decrease(samples=int(ok.sum()), capped=capped, max_psi_dot=mx(dot[ok]), max_psi_dot_at=at,
                    intervals=int(rate.size), max_rate=mx(rate),
                    max_integrator_share=max(mx(share), 0.0), max_local_error=max(mx(lerr), 0.0),
                    max_reference_rate=mx(ref), reference_error=max(mx(referr), 0.0),
                    contradictions=int(bad_pt.sum()) + bad_ref)


def _tracking(system, tq, tx, dt, delta, log10_mu, failed: int = 0) -> Tracking:
    R, T, n = tq.shape
    Q, X = tq.reshape(-1, n), tx.reshape(-1, 2)
    fin = np.all(np.isfinite(Q), axis=1)
    J = np.full(Q.shape[0], np.nan)
    if fin.any():
        J[fin] = system.aux(Q[fin], X[fin])["J"]
    J = J.reshape(R, T)
    with np.errstate(invalid="ignore"):
        # left Riemann sum over the sample intervals of each run (a run ends at its last sample)
        outside = np.sum(np.isfinite(J[:, :-1]) & np.isfinite(J[:, 1:]) & (J[:, :-1] >= delta),
                         axis=1) * dt
        last = np.array([J[r][np.isfinite(J[r])][-1] if np.isfinite(J[r]).any() else np.nan
                         for r in range(R)])
    return Tracking(log10_mu=float(log10_mu), mean=float(np.mean(outside)),
                    median=float(np.median(outside)), max=float(np.max(outside)),
                    ended_in_J_below_delta=int(np.sum(last < delta)),
                    integration_failed=int(failed))


def _error_text(integrator: str, opts_dt: float, rtol: float, atol: float) -> str:
    if integrator == "rk4":
        return (f"integrator error: fixed-step RK4, local error O(dt^5) per step of dt = "
                f"{opts_dt:g} s, measured against an 8-substep RK4 reference (max below)")
    return (f"integrator error: solve_ivp with rtol = {rtol:g}, atol = {atol:g} per solver step "
            "(dense output at the samples), measured against an 8-substep RK4 reference")


def moving_check(ws: Workspace, certificate: dict, *, runs: int = 20, seed: int = 0,
                 starts: str = "mixed", integrator: str = "rk4", law: str | None = None,
                 t_final: float | None = None, region: str = "F3") -> MovingCheck:
    """Simulate a moving-target certificate's law at its certified gain (see the module).

    Parameters
    ----------
    ws : Workspace
        Must equal the certificate's embedded workspace (checked by the caller).
    certificate : dict
        With ``conditions.moving_target`` of a moving target.
    runs, seed : int
    starts : {"uniform", "adversarial", "mixed"} or array_like (runs, N, 2)
        Sampled through F' (seeded), or given in the file's frame.
    integrator : {"rk4", "adaptive"}
    law : {"psi", "scheduled", "paper"}, optional
        Default the certificate's law (``conditions.moving_target.law``).
    t_final : float, optional
        Default ``simulation.t_final``.
    region : {"F3", "off_saddle"}
        Check the condition on all of F3, or ``off_saddle``'s on F3 minus the navigation
        record's saddle and undecided boxes (see the module).

    Returns
    -------
    MovingCheck
    """
    mt = moving_target_of(certificate)
    if mt is None:
        raise ArgumentError("certificate.conditions.moving_target: missing or a static target")
    law = mt.get("law") if law is None else law
    if law not in LAWS:
        raise ArgumentError(f"law: must be one of {LAWS}, got {law!r}")
    if region not in REGIONS:
        raise ArgumentError(f"region: must be one of {REGIONS}, got {region!r}")
    checked = region  # (``region`` is the target region below)
    rec = (mt.get("laws") or {}).get(law)
    excluded, where = None, "moving_target"
    if region == "off_saddle":
        off = mt.get("off_saddle")
        if not isinstance(off, dict):
            raise ArgumentError("certificate.conditions.moving_target.off_saddle: missing")
        excluded = (excluded_boxes(certificate), excluded_boxes(certificate, near=True))
        where = "moving_target.off_saddle"
        rec = {**(rec or {}), **((off.get("laws") or {}).get(law) or {})}
        rec["verdict"] = rec.get("holds_at_gain")
    if not isinstance(rec, dict) or not isinstance(rec.get("log10_mu_min"), dict):
        raise ArgumentError(f"certificate.conditions.{where}.laws.{law}: missing")
    name = f"certificate.conditions.{where}.laws.{law}.log10_mu_min"
    lo = _float(rec["log10_mu_min"].get("lower"), f"{name}.lower")
    hi = _float(rec["log10_mu_min"].get("upper"), f"{name}.upper")
    own = _float(rec.get("log10_mu"), f"certificate.conditions.moving_target.laws.{law}."
                                      "log10_mu")
    if isinstance(starts, str) and starts not in ("uniform", "adversarial", "mixed"):
        raise ArgumentError(f"starts: the check needs starts spread through F' (uniform, "
                            f"adversarial or mixed), got {starts!r}")
    certified = math.isfinite(hi) or hi == -math.inf
    log10_mu = hi if math.isfinite(hi) else own
    if not certified:  # no certified value of mu: nothing to cross-check
        return MovingCheck(
            law=law, certificate_verdict=str(rec.get("verdict")), log10_mu_min=(lo, hi),
            log10_mu=float(own), certified_gain=False, v_max=None, runs=0, t_final=math.nan,
            dt=math.nan, integrator=integrator, integrator_error="", decrease=None,
            tracking=None, tracking_slower=None, region=checked)
    wsn = _noise_free(ws)
    system = build_system(wsn)
    c = ws.certification
    region = ws.target.region
    center = (float(region.center[0]), float(region.center[1]))
    geo = {"delta": float(c.delta), "epsilon": float(c.epsilon), "center": center,
           "radius": float(region.radius)}
    if isinstance(starts, str):
        rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(0, 18)))
        q0, _ = sample_starts(system, int(runs), rng=rng, kind=starts,
                              x=system.to_model(ws.target.start))
        given = system.from_model(q0.reshape(q0.shape[0], -1, 2))
    else:
        given = np.asarray(starts, dtype=float)

    cap = DEFAULT_V_MAX if ws.simulation.v_max is None else float(ws.simulation.v_max)

    def simulate(l10):
        cl = ControlLaw(law, log10_mu=float(l10), v_max=None if law == "paper" else cap)
        over = {"law": cl, "delta": float(c.delta), "store_every": 1}
        if t_final is not None:
            over["t_final"] = float(t_final)
        res = monte_carlo(system, starts=given, seed=seed, integrator=integrator, store=True,
                          **over)
        tr = res.trajectories
        tq = system.to_model(tr["q"]).reshape(tr["q"].shape[0], tr["q"].shape[1], -1)
        tx = system.to_model(tr["x"])
        return cl, res, tq, tx

    cl, res, tq, tx = simulate(log10_mu)
    opts = res.settings["options"]
    dt = float(opts["dt"])
    dec = _decrease(system, cl, tq, tx, dt, **geo, excluded=excluded)
    slow = simulate(log10_mu - SLOWER)
    return MovingCheck(
        law=law, certificate_verdict=str(rec.get("verdict")), log10_mu_min=(lo, hi),
        log10_mu=float(log10_mu), certified_gain=certified, runs=res.n_runs,
        v_max=None if law == "paper" else cap,
        t_final=float(opts["t_final"]), dt=dt, integrator=integrator,
        integrator_error=_error_text(integrator, dt, float(opts["rtol"]), float(opts["atol"])),
        decrease=dec, tracking=_tracking(system, tq, tx, dt, float(c.delta), log10_mu,
                                         res.summary()["integration_failed"]),
        tracking_slower=_tracking(system, slow[2], slow[3], dt, float(c.delta),
                                  log10_mu - SLOWER, slow[1].summary()["integration_failed"]),
        region=checked)
