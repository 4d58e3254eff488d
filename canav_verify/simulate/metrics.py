"""Per-run metrics, accumulated along a trajectory, and the frozen result objects.

Both integrators feed the same :class:`MetricAccumulator` with the states at the sample times
``k dt`` (the fixed-step one step by step for a batch of runs, the adaptive one all samples of one
run at once), so the two report the same quantities by the same definitions:

* minimum clearance per pair (metres between disc edges, from the generated ``beta'_ij``);
* minimum SNR per robot (dB, the channel's bilinear map) and the first time a packet-dropping
  receiver loses its link (SNR below threshold, eq 10);
* entry into F_d(delta) (eq 22: ``J < delta`` and ``||q_i - q_j|| >= d_ij``): the first time, by
  linear interpolation of ``g = min(delta - J, min_ij ||q_i - q_j|| - d_ij)`` between samples
  (the adaptive integrator overrides it with its event time), and the fraction of samples in it;
* the final J and ``log10 ||grad_q phi||`` at the true target, and "stuck": ``||grad_q phi||``
  below a tolerance while ``J >= delta``, a local-minimum candidate reported with its
  configuration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.simulate.control import law_velocity

__all__ = ["MetricAccumulator", "RunResult", "MonteCarloResult", "check_start", "points_q",
           "point_x", "final_assessment"]

_LOG10E = math.log10(math.e)


def _num(v):
    """A JSON-friendly float: None for NaN, the strings "inf"/"-inf" for infinities."""
    if v is None:
        return None
    v = float(v)
    if math.isnan(v):
        return None
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def points_q(system, q) -> list:
    """A flat model-frame configuration (2N,) as file-frame ``[[x, y], ...]``."""
    return system.from_model(np.asarray(q, dtype=float).reshape(-1, 2)).tolist()


def point_x(system, x) -> list:
    """A model-frame point (2,) as a file-frame ``[x, y]``."""
    return system.from_model(np.asarray(x, dtype=float)).tolist()


def check_start(system, beta: np.ndarray, indices) -> None:
    """Raise :class:`ArgumentError` naming the first run that starts outside F."""
    bad = np.nonzero(np.any(beta <= 0, axis=1))[0]
    if bad.size:
        r = int(bad[0])
        p = int(np.argmin(beta[r]))
        raise ArgumentError(f"q0[{r}]: run {indices[r]} starts outside the free space "
                            f"(pair {system.pair_label(system.pair_keys[p])}, "
                            f"beta' = {beta[r, p]:.3g})")


def final_assessment(system, q: np.ndarray, x: np.ndarray, J_end: np.ndarray, ok: np.ndarray,
                     *, delta: float, stuck_tol: float, critical_tol: float = 1e-6,
                     law=None) -> dict:
    """``log10 ||grad_q phi||`` at the final states and the "stuck" verdicts.

    phi is a decreasing function of ``t = ln beta' - kappa ln J`` (eq 27:
    ``phi = (1 + e^t)^(-1/kappa)``), so ``grad phi = -(phi sigmoid(t) / kappa) grad t`` and
    ``ln ||grad t|| = ln kappa + ln ||grad phi|| - ln phi + softplus(-t)`` from the evaluator's
    log-space outputs. A run is stuck when ``J >= delta`` and the law's gradient (``grad phi``
    for the paper's law, ``grad phi / (1 - w)`` or ``grad psi`` for the others: the speed over
    ``mu``) is below ``stuck_tol``. A stuck state is a ``"critical-point"`` candidate when also
    ``||grad t|| < critical_tol`` (1/m), and a ``"plateau"`` otherwise: phi is flat there
    (saturated near 1 where ``J^kappa >> beta'``, or near 0 where ``beta' >> J^kappa``) and its
    gradient is negligible although the configuration is not critical. Only the paper's law has
    a plateau: the other two laws cancel the saturation, so a stuck state under them is a
    ``"critical-point"`` candidate.
    """
    k = system.kappa
    res = system.log_phi(q, x)
    lg = res.log_grad_q_norm
    t = res.log_beta - k * res.log_J
    with np.errstate(invalid="ignore", over="ignore"):
        lt = math.log(k) + lg - res.log_phi + np.logaddexp(0.0, -t)
    paper = law is None or law.kind == "paper"
    if paper:
        lu = lg
    else:
        _, ls, _, _ = law_velocity(law, res, k)
        lu = ls - law.log10_mu * math.log(10.0)
    stuck = ok & (J_end >= delta) & (lu < math.log(stuck_tol))
    critical = (lt < math.log(critical_tol)) | (not paper)
    kind = np.where(~stuck, None, np.where(critical, "critical-point", "plateau"))
    return {"log10_grad_phi": lg * _LOG10E, "log10_grad_t": lt * _LOG10E, "stuck": stuck,
            "kind": kind}


class MetricAccumulator:
    """Running metrics of a batch of runs (mutable; results are frozen :class:`RunResult`).

    Parameters
    ----------
    system : System
    batch : int
    delta : float
        ``delta`` of F_d (eq 22).
    """

    def __init__(self, system, batch: int, *, delta: float):
        self.system = system
        self.delta = float(delta)
        P = len(system.pair_keys)
        N = system.n_robots
        self.min_clear = np.full((batch, P), np.inf)
        self.min_snr = np.full((batch, N), np.inf)
        self.t_disconnect = np.full(batch, np.nan)
        self.t_fd = np.full(batch, np.nan)
        self.n_in = np.zeros(batch, dtype=np.int64)
        self.n_samples = np.zeros(batch, dtype=np.int64)
        self._prev_g = np.full(batch, np.nan)
        self._prev_t = np.full(batch, np.nan)
        self._prev_margin = np.full(batch, np.nan)
        self.last_J = np.full(batch, np.nan)

    def fd_margin(self, J: np.ndarray, beta: np.ndarray) -> np.ndarray:
        """``g = min(delta - J, min_ij ||q_i - q_j|| - d_ij)``: positive exactly in F_d (eq 22)."""
        g = self.delta - J
        if self.system.robot_pairs:
            dist = self.system.robot_distances(beta)
            g = np.minimum(g, np.min(dist - self.system.d_robot_pairs, axis=1))
        return g

    def _evaluate(self, q, x):
        sysm = self.system
        out = sysm.aux(q, x)
        J, beta = out["J"], out["beta_terms"]
        clear = sysm.clearance(beta)
        g = self.fd_margin(J, beta)
        snr = sysm.snr(q.reshape(q.shape[0], -1, 2))
        margin = None
        if snr is not None and sysm.packet_dropping:
            margin = np.min(snr, axis=1) - sysm.threshold_db
        return J, beta, clear, g, snr, margin

    def update_batch(self, rows: np.ndarray, t: float, q: np.ndarray, x: np.ndarray) -> dict:
        """Add one sample at time ``t`` for each run in ``rows`` (distinct run indices).

        Parameters
        ----------
        rows : ndarray of int (K,)
        t : float
        q, x : ndarray (K, 2N), (K, 2)
            States and true target positions (model frame).

        Returns
        -------
        dict
            ``J``, ``beta`` and ``g`` of the samples (for the integrators' own checks).
        """
        J, beta, clear, g, snr, margin = self._evaluate(q, x)
        self.min_clear[rows] = np.minimum(self.min_clear[rows], clear)
        self.n_in[rows] += g > 0
        self.n_samples[rows] += 1
        if snr is not None:
            self.min_snr[rows] = np.minimum(self.min_snr[rows], snr)
        self._cross_batch(self.t_fd, self._prev_g, rows, t, g)
        if margin is not None:
            self._cross_batch(self.t_disconnect, self._prev_margin, rows, t, -margin)
        self._prev_t[rows] = t
        self.last_J[rows] = J
        return {"J": J, "beta": beta, "g": g}

    def _cross_batch(self, store, prev, rows, t, v):
        """First time ``v`` becomes > 0, linear interpolation from the previous sample."""
        new = np.isnan(store[rows]) & (v > 0)
        if new.any():
            r = rows[new]
            p, tp, vn = prev[r], self._prev_t[r], v[new]
            with np.errstate(invalid="ignore", divide="ignore"):
                ti = tp + (t - tp) * (0.0 - p) / (vn - p)
            store[r] = np.where(np.isnan(p) | (p == vn), t, ti)
        prev[rows] = v

    def update_series(self, r: int, t: np.ndarray, q: np.ndarray, x: np.ndarray) -> dict:
        """Add the samples of run ``r`` at the increasing times ``t`` (K,) in one call."""
        J, beta, clear, g, snr, margin = self._evaluate(q, x)
        self.min_clear[r] = np.minimum(self.min_clear[r], clear.min(axis=0))
        self.n_in[r] += int(np.sum(g > 0))
        self.n_samples[r] += len(t)
        if snr is not None:
            self.min_snr[r] = np.minimum(self.min_snr[r], snr.min(axis=0))
        self._cross_series(self.t_fd, self._prev_g, r, t, g)
        if margin is not None:
            self._cross_series(self.t_disconnect, self._prev_margin, r, t, -margin)
        self._prev_t[r] = t[-1]
        self.last_J[r] = J[-1]
        return {"J": J, "beta": beta, "g": g}

    def _cross_series(self, store, prev, r, t, v):
        if math.isnan(store[r]) and np.any(v > 0):
            k = int(np.argmax(v > 0))
            p, tp = (prev[r], self._prev_t[r]) if k == 0 else (v[k - 1], t[k - 1])
            store[r] = t[k] if (math.isnan(p) or p == v[k]) else tp + (t[k] - tp) * (-p) / (
                v[k] - p)
        prev[r] = v[-1]

    def run_result(self, r: int, **fields) -> RunResult:
        """Freeze run ``r``'s metrics into a :class:`RunResult` (``fields``: the rest)."""
        sysm = self.system
        clear = {sysm.pair_label(k): float(self.min_clear[r, p])
                 for p, k in enumerate(sysm.pair_keys)}
        names = [rb.name for rb in sysm.workspace.robots]
        snr = ({n: float(self.min_snr[r, i]) for i, n in enumerate(names)}
               if sysm.snr_map is not None else None)
        n = max(int(self.n_samples[r]), 1)
        return RunResult(
            min_clearance=clear, min_snr_db=snr,
            connectivity_lost=not math.isnan(self.t_disconnect[r]),
            connectivity_lost_time=None if math.isnan(self.t_disconnect[r])
            else float(self.t_disconnect[r]),
            reached_Fd=not math.isnan(self.t_fd[r]),
            time_to_Fd=None if math.isnan(self.t_fd[r]) else float(self.t_fd[r]),
            fraction_in_Fd=float(self.n_in[r]) / n,
            **fields)


@dataclass(frozen=True)
class RunResult:
    """Outcome and metrics of one simulated run (coordinates in the workspace file's frame).

    Attributes
    ----------
    index : int
        Run index in its Monte Carlo batch (reproducible from the batch's seed and this index).
    outcome : str
        ``"completed"`` (reached ``t_final``), ``"collision"`` or ``"integration-failed"``
        (a step left the free space without an end state outside it: use a smaller ``dt``).
    integrator : str
        ``"rk4"`` or ``"adaptive"``.
    law : str
        Label of the control law (marks the laws that are not the paper's).
    q0, x0 : list
        Initial robot positions ``[[x, y], ...]`` and target position.
    t_end : float
        Time the run ended.
    collision_pair : str or None
        Which pair collided (``"r1-r2"``, ``"r1-obstacle[0] (...)"``, ``"r1-boundary"``).
    collision_time : float or None
    min_clearance : dict
        Pair label -> smallest clearance (m) along the run.
    min_snr_db : dict or None
        Robot name -> smallest SNR (dB) along the run (None for a perfect link).
    connectivity_lost, connectivity_lost_time
        A packet-dropping receiver's SNR fell below the threshold (eq 10), and when first.
    reached_Fd, time_to_Fd, fraction_in_Fd
        Entry into F_d(delta) (eq 22), its first time, and the fraction of sample times in it.
    final_J, final_log10_grad_phi : float
        At the final state and the true target.
    stuck : bool
        ``||grad_q phi|| < stuck_tol`` and ``J >= delta`` at the end: a local-minimum candidate.
    stuck_kind : str or None
        ``"critical-point"`` (also ``||grad t||`` small, ``t = ln beta' - kappa ln J``) or
        ``"plateau"`` (phi flat but not critical there).
    final_log10_grad_t : float
        ``log10 ||grad_q t||`` at the end (see :func:`final_assessment`).
    final_q, final_x : list
        The final configuration (the candidate's configuration when ``stuck``).
    speed_underflow, speed_overflow : bool
        The speed (``mu ||grad phi||`` for the paper's law) was not representable at some evaluation (below
        the smallest normal double although ``grad phi != 0``, or above the largest one).
    messages : tuple of str
    """

    index: int
    outcome: str
    integrator: str
    law: str
    q0: list
    x0: list
    t_end: float
    collision_pair: str | None
    collision_time: float | None
    min_clearance: dict
    min_snr_db: dict | None
    connectivity_lost: bool
    connectivity_lost_time: float | None
    reached_Fd: bool
    time_to_Fd: float | None
    fraction_in_Fd: float
    final_J: float
    final_log10_grad_phi: float
    stuck: bool
    stuck_kind: str | None
    final_log10_grad_t: float
    final_q: list
    final_x: list
    speed_underflow: bool = False
    speed_overflow: bool = False
    messages: tuple = ()

    @property
    def collision(self) -> bool:
        """Whether the run ended in a collision."""
        return self.outcome == "collision"

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON types; NaN as null, infinities as "inf"/"-inf")."""
        out = {}
        for k in self.__dataclass_fields__:
            v = getattr(self, k)
            if isinstance(v, float):
                v = _num(v)
            elif isinstance(v, dict):
                v = {a: _num(b) for a, b in v.items()}
            elif isinstance(v, tuple):
                v = list(v)
            out[k] = v
        out["collision"] = self.collision
        return out


@dataclass(frozen=True)
class MonteCarloResult:
    """A batch of runs and its summary.

    Attributes
    ----------
    runs : tuple of RunResult
    settings : dict
        Workspace name, seed, integrator, law, t_final, dt, estimate, delta, kappa, ...
    seconds : float
        Wall-clock time of the integration.
    trajectories : dict or None
        ``t`` (T,), ``q`` (runs, T, N, 2), ``x`` (runs, T, 2) in the file's frame (NaN after a
        run ended), when stored.
    """

    runs: tuple
    settings: dict
    seconds: float = 0.0
    trajectories: dict | None = field(default=None, repr=False, compare=False)

    @property
    def n_runs(self) -> int:
        """Number of runs."""
        return len(self.runs)

    @property
    def n_collisions(self) -> int:
        """Runs that ended in a collision."""
        return sum(r.collision for r in self.runs)

    @property
    def n_stuck(self) -> int:
        """Runs that ended at a local-minimum candidate outside F_d."""
        return sum(r.stuck for r in self.runs)

    @property
    def n_reached_Fd(self) -> int:
        """Runs that entered F_d(delta)."""
        return sum(r.reached_Fd for r in self.runs)

    def summary(self) -> dict[str, Any]:
        """Aggregate figures (JSON types)."""
        runs = self.runs
        times = [r.time_to_Fd for r in runs if r.time_to_Fd is not None]
        clear = [min(r.min_clearance.values()) for r in runs if r.min_clearance]
        snr = [min(r.min_snr_db.values()) for r in runs if r.min_snr_db]
        return {
            "runs": len(runs),
            "collisions": self.n_collisions,
            "integration_failed": sum(r.outcome == "integration-failed" for r in runs),
            "stuck": self.n_stuck,
            "reached_Fd": self.n_reached_Fd,
            "connectivity_lost": sum(r.connectivity_lost for r in runs),
            "speed_underflow": sum(r.speed_underflow for r in runs),
            "speed_overflow": sum(r.speed_overflow for r in runs),
            "time_to_Fd_median": _num(np.median(times)) if times else None,
            "time_to_Fd_max": _num(max(times)) if times else None,
            "fraction_in_Fd_mean": _num(np.mean([r.fraction_in_Fd for r in runs]))
            if runs else None,
            "min_clearance": _num(min(clear)) if clear else None,
            "min_snr_db": _num(min(snr)) if snr else None,
            "final_J_median": _num(np.median([r.final_J for r in runs])) if runs else None,
            "ended_in_J_below_delta": sum(r.final_J < self._delta for r in runs),
        }

    @property
    def _delta(self) -> float:
        return float((self.settings.get("options") or {}).get("delta", math.nan))

    def advice(self) -> tuple:
        """Why runs ended stuck, failed or outside F_d, and what to change (plain sentences)."""
        runs, out = self.runs, []
        plateau = [r for r in runs if r.stuck_kind == "plateau"]
        if plateau:
            lg = max(r.final_log10_grad_phi for r in plateau)
            out.append(
                f"{len(plateau)} of {len(runs)} run(s) ended on phi's plateau: J^kappa >> beta' "
                f"there, phi = 1 to double precision and ||grad phi|| <= 10^{lg:.3g}, so the "
                "paper's speed mu ||grad phi|| is negligible although the configuration is not "
                "critical. Use law = \"psi\" or \"scheduled\" ([simulation] law, or --law): "
                "they follow the same directions without the plateau; or raise the paper's mu "
                "(navigation.log10_mu, which the certificate is about).")
        crit = [r for r in runs if r.stuck_kind == "critical-point"]
        if crit:
            out.append(f"{len(crit)} run(s) ended at a critical point of phi outside F_d "
                       "(a local-minimum candidate): see final_q of those runs.")
        failed = [r for r in runs if r.outcome == "integration-failed"]
        if failed:
            out.append(f"{len(failed)} run(s) were stopped as integration failures (a step would "
                       "have left the free space F' even when shortened): reduce dt, cap the "
                       "speed ([simulation] v_max) or use --integrator adaptive.")
        return tuple(out)

    def to_dict(self) -> dict[str, Any]:
        """Settings, summary and every run (JSON types)."""
        return {"settings": self.settings, "summary": self.summary(),
                "advice": list(self.advice()),
                "seconds": self.seconds, "runs": [r.to_dict() for r in self.runs]}
