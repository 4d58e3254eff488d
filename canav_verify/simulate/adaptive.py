"""Adaptive integration of one run at a time with ``scipy.integrate.solve_ivp`` and events.

The right-hand side is the same as the fixed-step integrator's (the control law applied to the
generated ``grad_q phi`` at the target input of :mod:`.target`), so the two agree up to their
truncation errors. No step leaves F': a step ending outside F is rejected by the solver (the
right-hand side is NaN there), and one whose chord crosses a thin obstacle or a teammate is
refused and the span restarted with a shorter ``max_step`` (:func:`_span`); a run that cannot
continue is an ``integration-failed`` run, never a collision. Samples at the grid times come from
the solver's dense output. Events, located by the solver on its dense output:

* entry into F_d(delta): ``g = min(delta - J, min_ij ||q_i - q_j|| - d_ij)`` crosses 0 upwards;
* connectivity loss (packet-dropping receivers): ``min_j SNR(q_j) - threshold`` crosses 0
  downwards (the SNR is the channel's bilinear map).

With the fused estimate the estimate is held over each measurement period ``dt``, and with target
noise the target input has a kink at every node; in both cases the run is integrated node
interval by node interval (the right-hand side is smooth within one only), which is slower.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from canav_verify.simulate.control import law_velocity
from canav_verify.simulate.estimate import fuse
from canav_verify.simulate.fixed_step import speed_messages
from canav_verify.simulate.metrics import (
    MetricAccumulator,
    check_start,
    final_assessment,
    point_x,
    points_q,
)
from canav_verify.simulate.options import (
    SimOptions,
    measurement_noise,
    run_streams,
    target_paths,
)

__all__ = ["simulate_adaptive"]


class _Run:
    """The right-hand side and event functions of one run (mutable flags)."""

    def __init__(self, system, opts, path, acc):
        self.system, self.opts, self.path, self.acc = system, opts, path, acc
        self.x_hold = None
        self.under = self.over = False

    def x_control(self, t):
        return self.path.at(t) if self.x_hold is None else self.x_hold

    def rhs(self, t, y):
        res = self.system.log_phi(y[None, :], self.x_control(t)[None, :])
        u, _, under, over = law_velocity(self.opts.law, res, self.system.kappa)
        self.under |= bool(under[0])
        self.over |= bool(over[0])
        return u[0]

    def fd(self, t, y):
        out = self.system.aux(y[None, :], self.path.at(t)[None, :])
        return float(self.acc.fd_margin(out["J"], out["beta_terms"])[0])

    def link(self, t, y):
        snr = self.system.snr(y.reshape(1, -1, 2))
        return float(np.min(snr) - self.system.threshold_db)

    def events(self):
        ev = [_event(self.fd, terminal=False, direction=1.0)]
        if self.system.packet_dropping:
            ev.append(_event(self.link, terminal=False, direction=-1.0))
        return ev


def _event(fn, *, terminal: bool, direction: float):
    def f(t, y):
        return fn(t, y)

    f.terminal, f.direction = terminal, direction
    return f


_MAX_RETRIES = 24  # halvings of max_step tried when a solver step's chord leaves F'


def _span(run, t0, t1, y0, method, opts, first_step):
    """Integrate ``[t0, t1]`` with ``solve_ivp``, refusing steps whose chord leaves F'.

    A solver step ending outside F is rejected by the solver itself (the right-hand side is
    NaN there, so is its error estimate); a step whose chord between two accepted states
    crosses a thin obstacle or a teammate is refused here: the span is restarted from the last
    good state with ``max_step`` a quarter of the refused step. Returns ``(pieces, ok, why)``,
    ``pieces`` a list of ``(solution, ta, tb, y(tb))``, dense outputs valid on ``[ta, tb]``.
    """
    system = run.system
    pieces, t, y, max_step = [], t0, np.asarray(y0, dtype=float), np.inf
    for _ in range(_MAX_RETRIES):
        extra = {} if first_step is None else {"first_step": min(first_step, max_step)}
        sol = solve_ivp(run.rhs, (t, t1), y, method=method, events=run.events(),
                        dense_output=True, rtol=opts.rtol, atol=opts.atol, max_step=max_step,
                        **extra)
        ys = sol.y.T
        good = system.chord_clear(ys[:-1], ys[1:]) if len(ys) > 1 else np.ones(0, bool)
        if good.all():
            pieces.append((sol, t, float(sol.t[-1]), ys[-1]))
            if sol.status < 0:
                return pieces, False, (f"solve_ivp ({method}) failed at t = {sol.t[-1]:g} s: "
                                       f"{sol.message}")
            return pieces, True, ""
        b = int(np.argmin(good))  # first refused step: ys[b] -> ys[b + 1]
        if b > 0:
            pieces.append((sol, t, float(sol.t[b]), ys[b]))
        max_step = (sol.t[b + 1] - sol.t[b]) / 4.0
        t, y = float(sol.t[b]), ys[b]
    return pieces, False, (f"a solver step would have left the free space F' near t = {t:g} s "
                           f"even with max_step = {max_step:.3g} s (an integration failure, not "
                           "a collision): reduce rtol/atol or use the fixed-step integrator")


def _one(system, opts, q0, path, meas_rng, acc, r, noisy):
    """Integrate run ``r``; returns ``(outcome, t_end, q_end, pair, t_coll, messages, states)``."""
    n, dt = opts.n_steps, opts.dt
    N = system.n_robots
    run = _Run(system, opts, path, acc)
    grid = np.arange(n + 1) * dt
    states = [np.asarray(q0, dtype=float)]
    times = [0.0]
    outcome, msgs, pair, t_coll = "completed", [], -1, math.nan
    fd_times, link_times = [], []
    fused = opts.estimate == "fused"
    if fused:
        noise = measurement_noise(meas_rng, n, N)
        alpha, r_s = system.workspace.sensing.alpha, system.workspace.sensing.r_s
    if fused or noisy:
        # the input is smooth only between nodes: integrate node interval by node interval
        spans = [(k * dt, (k + 1) * dt, k) for k in range(n)]
    else:
        spans = [(0.0, n * dt, None)]
    y = states[0]
    method = opts.method or ("RK45" if len(spans) > 1 else "DOP853")
    for t0, t1, k in spans:
        if k is not None and fused:
            run.x_hold = fuse(y[None, :], path.at(t0)[None, :], noise[k][None],
                              alpha=alpha, r_s=r_s)[0]
        grid_k = np.array([t1]) if k is not None else grid[1:]
        first = t1 - t0 if k is not None else None
        pieces, ok, why = _span(run, t0, t1, y, method, opts, first)
        for sol, ta, tb, yb in pieces:
            fd_times += [te for te in sol.t_events[0] if ta <= te <= tb]
            if len(sol.t_events) > 1:
                link_times += [te for te in sol.t_events[1] if ta <= te <= tb]
            tg = grid_k[(grid_k > ta + 1e-12 * dt) & (grid_k <= tb + 1e-12 * dt)]
            if tg.size:
                inner = list(sol.sol(tg[:-1]).T) if tg.size > 1 else []
                states += inner + [yb if abs(tg[-1] - tb) <= 1e-12 * dt else sol.sol(tg[-1])]
                times += list(tg)
            y = yb
        if not ok:
            outcome = "integration-failed"
            msgs.append(why)
            tb = pieces[-1][2] if pieces else t0
            y = pieces[-1][3] if pieces else y
            if times[-1] < tb:
                states.append(y)
                times.append(tb)
            break
    t_arr = np.array(times)
    q_arr = np.array(states)
    x_arr = np.array([path.at(t) for t in t_arr])
    acc.update_series(r, t_arr, q_arr, x_arr)
    # exact event times refine the grid-interpolated ones
    if fd_times and (math.isnan(acc.t_fd[r]) or fd_times[0] < acc.t_fd[r]):
        acc.t_fd[r] = fd_times[0]
    if link_times and (math.isnan(acc.t_disconnect[r]) or link_times[0] < acc.t_disconnect[r]):
        acc.t_disconnect[r] = link_times[0]
    msgs += list(speed_messages(run.under, run.over))
    t_end = float(t_arr[-1])
    return outcome, t_end, q_arr[-1], pair, t_coll, msgs, (t_arr, q_arr, x_arr), run


def simulate_adaptive(system, q0, opts: SimOptions, *, seed: int = 0, indices=None,
                      store: bool = True):
    """Integrate runs one by one with ``solve_ivp`` (same arguments as ``simulate_rk4``).

    Returns
    -------
    runs : list of RunResult
    trajectories : dict or None
        Samples at the stored grid times (model frame; NaN after a run ended).
    seconds : float
    """
    t_start = time.perf_counter()
    q0 = np.array(q0, dtype=float)
    B, dim = q0.shape
    N = dim // 2
    indices = list(range(B)) if indices is None else [int(i) for i in indices]
    tgt_rngs, meas_rngs = run_streams(seed, indices)
    paths = target_paths(system, opts, tgt_rngs)
    acc = MetricAccumulator(system, B, delta=opts.delta)
    noisy = bool(np.any(np.asarray(system.workspace.target.Q) != 0))
    first = system.aux(q0, paths.nodes[:, 0])
    check_start(system, first["beta_terms"], indices)
    stored = opts.stored_steps if store else np.array([], dtype=int)
    traj_q = np.full((B, len(stored), dim), np.nan) if store else None
    runs = []
    for r in range(B):
        path = paths.subset(r)
        path = _SinglePath(path)
        outcome, t_end, q_end, pair, t_coll, msgs, (ts, qs, _), run = _one(
            system, opts, q0[r], path, meas_rngs[r], acc, r, noisy)
        if store:
            grid_t = stored * opts.dt
            for p, tk in enumerate(grid_t):
                hit = np.nonzero(np.isclose(ts, tk, rtol=0, atol=1e-9 * opts.dt))[0]
                if hit.size and tk <= t_end:
                    traj_q[r, p] = qs[hit[0]]
        x_end = path.at(t_end)
        fin = final_assessment(system, q_end[None, :], x_end[None, :], acc.last_J[r:r + 1],
                               np.array([outcome == "completed"]), delta=opts.delta,
                               stuck_tol=opts.stuck_tol, law=opts.law)
        runs.append(acc.run_result(
            r, index=indices[r], outcome=outcome, integrator="adaptive", law=opts.law.label,
            q0=points_q(system, q0[r]), x0=point_x(system, path.at(0.0)), t_end=t_end,
            collision_pair=system.pair_label(system.pair_keys[pair]) if pair >= 0 else None,
            collision_time=None if math.isnan(t_coll) else t_coll,
            final_J=float(acc.last_J[r]), final_log10_grad_phi=float(fin["log10_grad_phi"][0]),
            stuck=bool(fin["stuck"][0]), stuck_kind=fin["kind"][0],
            final_log10_grad_t=float(fin["log10_grad_t"][0]),
            final_q=points_q(system, q_end), final_x=point_x(system, x_end),
            speed_underflow=run.under, speed_overflow=run.over, messages=tuple(msgs)))
    traj = None
    if store:
        traj = {"t": stored * opts.dt, "q": traj_q.reshape(B, len(stored), N, 2),
                "x": paths.nodes[:, stored]}
    return runs, traj, time.perf_counter() - t_start


class _SinglePath:
    """One run's target path with ``at(t) -> (2,)``."""

    def __init__(self, paths):
        self._p = paths

    def at(self, t):
        return self._p.at(t, run=0)
