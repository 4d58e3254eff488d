"""Cross-check of certified gains by simulation: look for runs that contradict a claim.

The claims checked, and the lemmas they come from:

* ``collision-free`` (Lemma 3, needs a valid workspace): no run ever has ``beta'_ij <= 0``;
* ``no-spurious-minima`` (Lemmas 4 and 5, ``kappa > T`` and ``epsilon < eps_1``): no run ends
  at a critical point of phi outside F_d(delta);
* ``reaches-F_d`` (Lemma 6, for starts in F_3(delta, epsilon), ``sigma_max(Phi) < mu S``):
  every such run enters F_d(delta).

With a certificate (its ``conditions``), a claim is checked as ``certified`` when the verdicts it
rests on are ``holds``; without one, the gains are taken as claimed (``assumed``). Runs start
from many initial conditions (uniform over F and adversarial ones near obstacles, other robots
and the boundary) under the paper's law with the given gains and, by default, the lemmas'
setting: a perfect estimate and no target noise (footnote 4). Every contradicting run is
reported with its initial condition. A finite simulation cannot refute an asymptotic claim: a
run that has not entered F_d by ``t_final`` is a ``no-entry`` finding of ``finite-time``
strength; collisions and spurious minima are refutations with a witness.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.simulate.control import ControlLaw
from canav_verify.simulate.critical import KappaThreshold, kappa_threshold
from canav_verify.simulate.metrics import MonteCarloResult
from canav_verify.simulate.montecarlo import monte_carlo
from canav_verify.simulate.starts import sample_starts, start_regions
from canav_verify.simulate.system import build_system
from canav_verify.workspace import Workspace

__all__ = ["Contradiction", "CrossCheck", "cross_check", "certified_T"]

CLAIMS = {
    "collision-free": ("Lemma 3", ("validity",)),
    "no-spurious-minima": ("Lemmas 4-5", ("validity", "lemma4", "lemma5")),
    "reaches-F_d": ("Lemma 6", ("validity", "lemma4", "lemma6")),
}


@dataclass(frozen=True)
class Contradiction:
    """A run that contradicts (or, for ``no-entry``, does not confirm) a claim.

    Attributes
    ----------
    kind : str
        ``"collision"``, ``"local-minimum"``, ``"plateau"`` or ``"no-entry"``.
    claim : str
        The claim it is about (see :data:`CLAIMS`).
    claim_status : str
        ``"certified"``, ``"assumed"`` or ``"not certified"`` (then only an observation).
    strength : str
        ``"refutation"`` (a witness) or ``"finite-time"``.
    run : int
        Run index.
    start_label, start_region : str
        How the start was drawn, and its region (F_d, F_0 ... F_3, eqs 22-26).
    q0, x0 : list
        Initial condition (file frame).
    detail : str
    final_q : list
    """

    kind: str
    claim: str
    claim_status: str
    strength: str
    run: int
    start_label: str
    start_region: str
    q0: list
    x0: list
    detail: str
    final_q: list

    @property
    def contradicts(self) -> bool:
        """Whether a claimed (certified or assumed) statement is refuted."""
        return self.strength == "refutation" and self.claim_status != "not certified"

    def to_dict(self) -> dict[str, Any]:
        """JSON types."""
        return {**self.__dict__, "contradicts": self.contradicts}


@dataclass(frozen=True)
class CrossCheck:
    """Result of :func:`cross_check`."""

    gains: dict
    claims: dict
    contradictions: tuple
    regions: dict
    monte_carlo: MonteCarloResult
    threshold: KappaThreshold | None = None

    @property
    def consistent(self) -> bool:
        """No claimed statement refuted by a witness."""
        return not any(c.contradicts for c in self.contradictions)

    def to_dict(self) -> dict[str, Any]:
        """JSON types."""
        return {"gains": self.gains, "claims": self.claims, "consistent": self.consistent,
                "start_regions": self.regions,
                "contradictions": [c.to_dict() for c in self.contradictions],
                "summary": self.monte_carlo.summary(),
                "kappa_threshold": None if self.threshold is None else self.threshold.to_dict()}


def certified_T(certificate: dict) -> float | None:
    """The smallest finite sound upper side among ``T_eq32``, ``T_eq33``, ``T_eq36`` (Lemma 4)."""
    lem = (certificate or {}).get("conditions", {}).get("lemma4", {})
    ups = []
    for name in ("T_eq32", "T_eq33", "T_eq36"):
        v = (lem.get(name) or {}).get("upper")
        if isinstance(v, (int, float)) and math.isfinite(v):
            ups.append(float(v))
    return min(ups) if ups else None


def _claim_status(certificate) -> dict:
    if certificate is None:
        return {c: "assumed" for c in CLAIMS}
    cond = certificate.get("conditions")
    if not isinstance(cond, dict):
        raise ArgumentError("certificate: has no 'conditions' object")
    out = {}
    for c, (_, needs) in CLAIMS.items():
        ok = all((cond.get(n) or {}).get("verdict") == "holds" for n in needs)
        out[c] = "certified" if ok else "not certified"
    return out


def _gains(ws, certificate, kappa, log10_mu, delta, epsilon):
    echo = (certificate or {}).get("workspace") or {}
    nav = echo.get("navigation", {})
    cert = echo.get("certification", {})
    if kappa is None:
        kappa = nav.get("kappa", ws.navigation.kappa)
    if log10_mu is None:
        if "log10_mu" in nav:
            log10_mu = nav["log10_mu"]
        elif "mu" in nav:
            log10_mu = math.log10(nav["mu"])
        else:
            log10_mu = ws.navigation.log10_mu_value
    delta = cert.get("delta", ws.certification.delta) if delta is None else delta
    epsilon = cert.get("epsilon", ws.certification.epsilon) if epsilon is None else epsilon
    for name, v in (("kappa", kappa), ("delta", delta), ("epsilon", epsilon)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ArgumentError(f"{name}: must be a finite number > 0, got {v!r}")
    if not (isinstance(log10_mu, (int, float)) and math.isfinite(log10_mu)):
        raise ArgumentError(f"log10_mu: must be finite, got {log10_mu!r}")
    return {"kappa": float(kappa), "log10_mu": float(log10_mu), "delta": float(delta),
            "epsilon": float(epsilon)}


def _with(ws: Workspace, g: dict, noise_free: bool) -> Workspace:
    d = ws.to_dict()
    d["navigation"] = {"kappa": g["kappa"], "log10_mu": g["log10_mu"]}
    d["certification"] = {**d["certification"], "delta": g["delta"], "epsilon": g["epsilon"]}
    if noise_free:
        d["target"] = {**d["target"], "Q": [[0.0, 0.0], [0.0, 0.0]]}
    return Workspace.from_dict(d)


def cross_check(ws: Workspace, *, kappa: float | None = None, log10_mu: float | None = None,
                delta: float | None = None, epsilon: float | None = None,
                certificate: dict | None = None, runs: int = 200, seed: int = 0,
                adversarial_fraction: float = 0.5, t_final: float | None = None,
                estimate: str = "perfect", noise_free: bool = True,
                search_kappa: bool = False, kappa_range=(0.5, 1e3),
                search_starts: int = 64, starts=None, integrator: str = "rk4",
                law: ControlLaw | None = None) -> CrossCheck:
    """Simulate the paper's law with the given gains and report runs that contradict a claim.

    Parameters
    ----------
    ws : Workspace
    kappa, log10_mu, delta, epsilon : float, optional
        The gains (default: the certificate's echoed workspace, else ``ws``).
    certificate : dict, optional
        A certificate (``conditions`` decide which claims are certified).
    runs : int
        Number of runs.
    seed : int
    adversarial_fraction : float
        Share of the starts drawn near collisions (the rest uniform over F).
    t_final : float, optional
        Default ``simulation.t_final``.
    estimate : {"perfect", "fused"}
        The lemmas assume a perfect estimate.
    noise_free : bool
        Drop the target noise (Lemma 6's proof assumes ``w`` negligible).
    search_kappa : bool
        Also bisect for the empirical kappa threshold of spurious minima and compare it with
        the certified T (:func:`~canav_verify.simulate.critical.kappa_threshold`).
    kappa_range : (float, float)
        Bisection interval.
    search_starts : int
        Starts of each minima search.
    starts : array_like (n, N, 2), optional
        Extra initial conditions to check (file frame), appended to the sampled ones.
    integrator : {"rk4", "adaptive"}
    law : ControlLaw, optional
        Default the paper's law with the gains; the others share its directions and critical
        points (:mod:`.control`).

    Returns
    -------
    CrossCheck
    """
    if not (0 <= adversarial_fraction <= 1):
        raise ArgumentError(f"adversarial_fraction: must lie in [0, 1], got "
                            f"{adversarial_fraction!r}")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ArgumentError(f"runs: must be an integer >= 1, got {runs!r}")
    status = _claim_status(certificate)
    g = _gains(ws, certificate, kappa, log10_mu, delta, epsilon)
    wsg = _with(ws, g, noise_free)
    system = build_system(wsg)
    n_adv = int(round(runs * adversarial_fraction))
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(0, 3)))
    xm = system.to_model(wsg.target.start)
    qa, la = sample_starts(system, runs - n_adv, rng=rng, kind="uniform", x=xm)
    qb, lb = sample_starts(system, n_adv, rng=rng, kind="adversarial", epsilon=g["epsilon"],
                           x=xm)
    q0 = np.concatenate([qa, qb])
    labels = la + lb
    if starts is not None:
        extra = np.asarray(starts, dtype=float).reshape(-1, wsg.n_robots, 2)
        q0 = np.concatenate([q0, system.to_model(extra).reshape(extra.shape[0], -1)])
        labels += ["given"] * extra.shape[0]
        runs = q0.shape[0]
    regions = start_regions(system, q0, xm, delta=g["delta"], epsilon=g["epsilon"])
    law = ControlLaw("paper", log10_mu=g["log10_mu"]) if law is None else law
    over = {"law": law, "delta": g["delta"], "estimate": estimate}
    if t_final is not None:
        over["t_final"] = float(t_final)
    mc = monte_carlo(system, runs=runs, seed=seed, starts=system.from_model(
        q0.reshape(runs, -1, 2)), store=False, integrator=integrator, **over)
    found = []
    for r, res in enumerate(mc.runs):
        base = dict(run=r, start_label=labels[r], start_region=regions[r], q0=res.q0,
                    x0=res.x0, final_q=res.final_q)
        if res.collision:
            found.append(Contradiction(
                kind="collision", claim="collision-free", claim_status=status["collision-free"],
                strength="refutation",
                detail=f"pair {res.collision_pair} collided at t = {res.collision_time:.6g} s",
                **base))
        elif res.stuck and res.stuck_kind == "critical-point":
            found.append(Contradiction(
                kind="local-minimum", claim="no-spurious-minima",
                claim_status=status["no-spurious-minima"], strength="refutation",
                detail=(f"ended outside F_d (J = {res.final_J:.6g} >= delta) with "
                        f"log10 ||grad phi|| = {res.final_log10_grad_phi:.3g}, "
                        f"log10 ||grad t|| = {res.final_log10_grad_t:.3g}: a local-minimum "
                        "candidate"), **base))
        elif res.stuck:
            found.append(Contradiction(
                kind="plateau", claim="reaches-F_d", claim_status=status["reaches-F_d"],
                strength="finite-time",
                detail=(f"stalled outside F_d: log10 ||grad phi|| = "
                        f"{res.final_log10_grad_phi:.3g} but log10 ||grad t|| = "
                        f"{res.final_log10_grad_t:.3g}: phi is flat there (J^kappa >> beta' "
                        "or beta' >> J^kappa) but not critical, and the speed mu ||grad phi|| "
                        "is negligible"), **base))
        elif not res.reached_Fd and regions[r] == "F_3":
            found.append(Contradiction(
                kind="no-entry", claim="reaches-F_d", claim_status=status["reaches-F_d"],
                strength="finite-time",
                detail=f"did not enter F_d by t = {res.t_end:g} s (final J = {res.final_J:.6g})",
                **base))
    thr = None
    if search_kappa:
        thr = kappa_threshold(system, kappa_lo=kappa_range[0], kappa_hi=kappa_range[1],
                              certified_T=certified_T(certificate) if certificate else None,
                              starts=search_starts, seed=seed, delta=g["delta"])
    counts = {k: regions.count(k) for k in ("F_d", "F_0", "F_1", "F_2", "F_3")}
    return CrossCheck(gains={**g, "runs": runs, "seed": seed, "estimate": estimate,
                             "noise_free": noise_free},
                      claims=status, contradictions=tuple(found), regions=counts,
                      monte_carlo=mc, threshold=thr)
