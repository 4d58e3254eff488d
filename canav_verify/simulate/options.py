"""Simulation settings and the per-run random streams shared by both integrators.

Randomness: run ``k`` of a batch seeded with ``seed`` draws from
``SeedSequence(seed, spawn_key=(k,))``, split into two independent streams, one for the target
noise ``w`` (eq 3) and one for the measurement noise ``v_j`` (eqs 4-5). A run is therefore
reproduced exactly from ``(seed, k)`` alone, whatever the batch it was simulated in and whichever
integrator integrates it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.simulate.control import ControlLaw
from canav_verify.simulate.target import TargetPaths, sample_target_paths

__all__ = ["SimOptions", "run_streams", "target_paths", "measurement_noise"]


@dataclass(frozen=True)
class SimOptions:
    """Settings of a simulation (keyword-only construction; validated).

    Parameters
    ----------
    t_final : float
        Duration (s).
    dt : float
        Step of the fixed-step integrator, sample spacing of the metrics and of the target path,
        and measurement period of the fused estimate (s).
    estimate : {"perfect", "fused"}
        The base station's target estimate: the true target, or the fusion of eqs 4-5 updated
        every ``dt`` and held in between.
    law : ControlLaw
        (:meth:`from_workspace` also takes a law's name, with the workspace's gain.)
    delta : float
        ``delta`` of F_d (eq 22).
    stuck_tol : float
        ``||grad_q phi||`` below which a final state outside F_d is reported as stuck.
    store_every : int or None
        Keep every ``store_every``-th sample of the trajectories (None: at most ~400 samples).
    rtol, atol : float
        Tolerances of the adaptive integrator.
    method : str or None
        ``scipy.integrate.solve_ivp`` method of the adaptive integrator (None: ``"DOP853"`` for
        one smooth span, ``"RK45"`` when integrating node interval by node interval).
    """

    t_final: float
    dt: float
    estimate: str
    law: ControlLaw
    delta: float
    stuck_tol: float = 1e-8
    store_every: int | None = None
    rtol: float = 1e-8
    atol: float = 1e-9
    method: str | None = None

    def __post_init__(self):
        for name in ("t_final", "dt", "delta", "stuck_tol", "rtol", "atol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ArgumentError(f"{name}: must be a finite number > 0, got {v!r}")
        if self.estimate not in ("perfect", "fused"):
            raise ArgumentError(f"estimate: must be 'perfect' or 'fused', got {self.estimate!r}")
        if not isinstance(self.law, ControlLaw):
            raise ArgumentError(f"law: must be a ControlLaw, got {type(self.law).__name__}")
        if self.store_every is not None and (not isinstance(self.store_every, int)
                                             or self.store_every < 1):
            raise ArgumentError(f"store_every: must be an integer >= 1, got {self.store_every!r}")

    @property
    def n_steps(self) -> int:
        """Number of steps ``ceil(t_final / dt)``."""
        return max(1, int(math.ceil(self.t_final / self.dt - 1e-9)))

    @property
    def stored_steps(self) -> np.ndarray:
        """Indices of the samples kept in the trajectories."""
        n = self.n_steps
        every = self.store_every or max(1, int(math.ceil(n / 400)))
        return np.unique(np.append(np.arange(0, n + 1, every), n))

    @classmethod
    def from_workspace(cls, ws, **overrides) -> SimOptions:
        """Defaults from ``ws.simulation``, ``ws.navigation`` and ``ws.certification``."""
        law = overrides.pop("law", None)
        if law is None or isinstance(law, str):
            sim = ws.simulation
            mu = ws.navigation.log10_mu_value if sim.log10_mu is None else sim.log10_mu
            kind = sim.law if law is None else law
            if kind == "paper":  # the certified gain, uncapped: the law the lemmas are about
                law = ControlLaw("paper", log10_mu=ws.navigation.log10_mu_value)
            else:
                law = ControlLaw(kind, log10_mu=mu, v_max=sim.v_max)
        base = cls(t_final=float(ws.simulation.t_final), dt=float(ws.simulation.dt),
                   estimate=ws.simulation.estimate, law=law,
                   delta=float(ws.certification.delta))
        try:
            return replace(base, **overrides)
        except TypeError as err:
            raise ArgumentError(f"options: {err}") from None

    def to_dict(self) -> dict:
        """Plain data (JSON types)."""
        return {"t_final": self.t_final, "dt": self.dt, "n_steps": self.n_steps,
                "estimate": self.estimate, "law": self.law.to_dict(), "delta": self.delta,
                "stuck_tol": self.stuck_tol, "rtol": self.rtol, "atol": self.atol,
                "method": self.method}


def run_streams(seed: int, indices) -> tuple[list, list]:
    """``(target_rngs, measurement_rngs)``, one generator each per run index."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ArgumentError(f"seed: must be an integer >= 0, got {seed!r}")
    tgt, meas = [], []
    for k in indices:
        a, b = np.random.SeedSequence(int(seed), spawn_key=(int(k),)).spawn(2)
        tgt.append(np.random.default_rng(a))
        meas.append(np.random.default_rng(b))
    return tgt, meas


def target_paths(system, opts: SimOptions, rngs) -> TargetPaths:
    """Target trajectories of the runs in the model frame (eq 3 integrated in its own frame)."""
    ws = system.workspace
    off = system.dynamics_offset
    x0_dyn = ws.to_centred(ws.target.start)
    paths = sample_target_paths(ws.target.Phi, ws.target.Q, x0_dyn,
                                t_final=opts.n_steps * opts.dt, h=opts.dt, rngs=rngs)
    return TargetPaths(h=paths.h, nodes=paths.nodes - off)


def measurement_noise(rng, n_steps: int, n_robots: int) -> np.ndarray:
    """Standard normal draws ``e`` of shape (n_steps, N, 2): ``v_j = sigma_j e_j`` at step k."""
    return rng.standard_normal((n_steps, n_robots, 2))
