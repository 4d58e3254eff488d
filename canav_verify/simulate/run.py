"""``run_simulation``: the entry point of ``canav simulate``.

Simulates a Monte Carlo batch and, with ``out_dir``, writes (atomically, DESIGN 3.5):

* ``simulation.json``: settings, summary and every run's metrics (JSON types);
* ``trajectories.npz``: ``t`` (T,), ``q`` (runs, T, N, 2), ``x`` (runs, T, 2) in the file's
  frame (NaN after a run ended), ``robot_names``;
* ``trajectories.png``: the paper's Figs. 3-5 style figure;
* ``phi_landscape.png``: the paper's Fig. 2: phi for robot 0 and the target's start, the other
  robots on the sweet-spot ring (the slice the report shows too,
  :func:`canav_verify.report.trajectories.ring_phi_slice`).
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np

from canav_verify._io import atomic_write_bytes, atomic_write_text
from canav_verify.errors import ArgumentError
from canav_verify.simulate.crosscheck import cross_check
from canav_verify.simulate.metrics import MonteCarloResult
from canav_verify.simulate.montecarlo import monte_carlo
from canav_verify.simulate.movingcheck import moving_check, moving_target_of
from canav_verify.simulate.navcheck import navigation_check, plot_kappa_scan, workspace_differences
from canav_verify.simulate.options import SimOptions
from canav_verify.simulate.plots import plot_trajectories
from canav_verify.simulate.system import build_system

__all__ = ["certificate_check", "run_simulation", "simulate_and_write", "summary_lines",
           "write_outputs"]


def run_simulation(ws, *, runs: int = 1, seed: int | None = None, out_dir=None,
                   starts="workspace", integrator: str = "rk4", landscape=None,
                   **overrides) -> MonteCarloResult:
    """Simulate ``ws`` and optionally write the outputs.

    Parameters
    ----------
    ws : Workspace
    runs : int
        Monte Carlo runs.
    seed : int, optional
        Default ``simulation.seed``.
    out_dir : path, optional
        Folder for ``simulation.json``, ``trajectories.npz``, ``trajectories.png`` and
        ``phi_landscape.png``.
    starts : str or array_like
        ``"workspace"`` (default), ``"uniform"``, ``"adversarial"``, ``"mixed"`` or an array
        (runs, N, 2) in the file's frame.
    integrator : {"rk4", "adaptive"}
    landscape : callable, optional
        ``landscape(ws, effective) -> Figure`` for ``phi_landscape.png`` (see
        :func:`write_outputs`).
    **overrides
        Fields of :class:`~canav_verify.simulate.options.SimOptions` (``t_final``, ``dt``,
        ``estimate``, ``law``, ``delta``, ...).

    Returns
    -------
    MonteCarloResult
    """
    return simulate_and_write(ws, runs=runs, seed=seed, out_dir=out_dir, starts=starts,
                              integrator=integrator, landscape=landscape, **overrides)[0]


def simulate_and_write(ws, *, runs: int = 1, seed: int | None = None, out_dir=None,
                       starts="workspace", integrator: str = "rk4", landscape=None,
                       **overrides):
    """:func:`run_simulation` that also returns the files written (name -> path; empty
    without ``out_dir``)."""
    system = build_system(ws)
    result = monte_carlo(system, runs=runs, seed=seed, starts=starts, integrator=integrator,
                         store=True, **overrides)
    paths = (write_outputs(result, system, out_dir, landscape=landscape)
             if out_dir is not None else {})
    return result, paths


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=130)
    return buf.getvalue()


def write_outputs(result: MonteCarloResult, system, out_dir, *,
                  landscape=None) -> dict[str, Path]:
    """Write the files of :func:`run_simulation` into ``out_dir``; returns name -> path.

    ``landscape(ws, effective) -> Figure`` draws ``phi_landscape.png`` (the command line passes
    :func:`canav_verify.report.trajectories.phi_landscape_figure`: the simulator does not import
    the report package, which imports the simulator); without it that file is not written.
    """
    out = Path(out_dir)
    paths = {}
    data = result.to_dict()
    paths["simulation.json"] = atomic_write_text(
        out / "simulation.json", json.dumps(data, indent=2, allow_nan=False) + "\n")
    tr = result.trajectories
    if tr is not None:
        buf = io.BytesIO()
        names = np.array([r.name for r in system.workspace.robots])
        np.savez_compressed(buf, t=tr["t"], q=tr["q"], x=tr["x"], robot_names=names)
        paths["trajectories.npz"] = atomic_write_bytes(out / "trajectories.npz", buf.getvalue())
        paths["trajectories.png"] = atomic_write_bytes(
            out / "trajectories.png", _png(plot_trajectories(result, system)))
    if landscape is not None:
        fig = landscape(system.workspace, system.prepared.effective.to_dict())
        paths["phi_landscape.png"] = atomic_write_bytes(out / "phi_landscape.png", _png(fig))
    return paths


def _g(v, unit: str = "", digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    return f"{v:.{digits}g}{unit}"


def summary_lines(data: dict) -> list[str]:
    """A compact table of a :meth:`MonteCarloResult.to_dict` for the command line.

    One header line (workspace, runs, integrator, law, seed, starts, time), one line per
    outcome count, the times and margins with 3 significant digits, then the advice.
    """
    st, sm = data.get("settings", {}), data.get("summary", {})
    opts = st.get("options", {})
    lw = opts.get("law") or {}
    law = lw.get("kind", "?") + ("" if lw.get("v_max") is None else f", cap {lw['v_max']:g} m/s")
    n = sm.get("runs", 0)
    rows = [
        ("ended with J < delta", f"{sm.get('ended_in_J_below_delta', '-')} / {n}"
         f"   (delta = {_g(opts.get('delta'))})"),
        ("entered F_d", f"{sm.get('reached_Fd', '-')} / {n}"),
        ("collisions", f"{sm.get('collisions', '-')}"),
        ("integration failed", f"{sm.get('integration_failed', '-')}"),
        ("stuck (J >= delta, grad ~ 0)", f"{sm.get('stuck', '-')}"),
        ("connectivity lost", f"{sm.get('connectivity_lost', '-')}"),
        ("time to F_d", f"median {_g(sm.get('time_to_Fd_median'), ' s')}, "
                        f"max {_g(sm.get('time_to_Fd_max'), ' s')}"),
        ("final J", f"median {_g(sm.get('final_J_median'))}"),
        ("min clearance", _g(sm.get("min_clearance"), " m")),
    ]
    if sm.get("min_snr_db") is not None:
        rows.append(("min SNR", _g(sm.get("min_snr_db"), " dB")))
    if sm.get("speed_underflow") or sm.get("speed_overflow"):
        rows.append(("speed under/overflow", f"{sm.get('speed_underflow')} / "
                                              f"{sm.get('speed_overflow')}"))
    head = (f"{st.get('workspace') or 'workspace'}: {n} run(s), {st.get('integrator')}, law "
            f"{law} (log10 mu = {_g((opts.get('law') or {}).get('log10_mu'))}), kappa "
            f"{_g(st.get('kappa'))}, starts {st.get('starts')}, seed {st.get('seed')}, "
            f"t_final {_g(opts.get('t_final'), ' s')}, {_g(data.get('seconds'), ' s', 2)} "
            "wall")
    w = max(len(k) for k, _ in rows)
    return [head] + [f"  {k:<{w}}  {v}" for k, v in rows] + [
        f"note: {a}" for a in data.get("advice", [])]


def _parse_kappas(text: str | None) -> list[float]:
    if text is None:
        return []
    try:
        ks = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise ArgumentError(f"--kappa-scan: expected numbers K1,K2,..., got {text!r}") from None
    if not ks or not all(math.isfinite(k) and k > 0 for k in ks):
        raise ArgumentError(f"--kappa-scan: expected finite kappas > 0, got {text!r}")
    return sorted(set(ks))


def certificate_check(ws, certificate: dict, *, runs: int, seed: int, starts: str,
                      integrator: str, law: str | None, kappa_scan: str | None, out_dir=None,
                      workspace_label: str = "the workspace"):
    """``canav simulate --certificate``: ``(summary, lines, written, ok)``.

    Refuses (:class:`ArgumentError`, exit 2) a certificate whose embedded workspace differs
    from ``ws`` (naming the fields) and starts that are not spread through F'. A certificate
    with ``conditions.navigation`` gets :func:`~.navcheck.navigation_check` (static target); one
    of a moving target (``conditions.moving_target.static`` false) also
    :func:`~.movingcheck.moving_check` (psi decreases in F3 at the certified gain, tracking at a
    hundred times less), under ``summary["moving_target"]``, with ``summary["contradicts"]``
    for either; an older one the claims cross-check of :mod:`.crosscheck`. ``ok`` is False on a
    contradiction.
    """
    diffs = workspace_differences(ws, certificate)
    if diffs:
        more = f" and {len(diffs) - 8} more" if len(diffs) > 8 else ""
        raise ArgumentError(f"--certificate: its embedded workspace differs from "
                            f"{workspace_label} in {', '.join(diffs[:8])}{more}")
    if starts == "workspace":
        raise ArgumentError("--starts: the certificate check needs starts spread through F' "
                            "(uniform, adversarial or mixed), not the file's starts")
    kappas = _parse_kappas(kappa_scan)
    written: dict[str, Path] = {}
    out = None if out_dir is None else Path(out_dir)
    moving = moving_target_of(certificate) is not None
    has_nav = "navigation" in (certificate.get("conditions") or {})
    if moving and not has_nav and kappas:
        raise ArgumentError("--kappa-scan: the certificate has no conditions.navigation")
    if has_nav:
        nc = navigation_check(ws, certificate, runs=runs, seed=seed, starts=starts,
                              integrator=integrator, law=law, kappa_scan=kappas)
        summary, lines, ok = nc.to_dict(), nc.lines(), not nc.contradicts
        if out is not None and nc.scan:
            written["kappa_scan.png"] = atomic_write_bytes(out / "kappa_scan.png",
                                                           _png(plot_kappa_scan(nc)))
    if moving:  # the target moves: psi must decrease in F3 at the certified gain (issue 18)
        mc = moving_check(ws, certificate, runs=runs, seed=seed, starts=starts,
                          integrator=integrator, law=law)
        if not has_nav:
            summary, lines, ok = {}, [], True
        summary = {**summary, "moving_target": mc.to_dict(),
                   "contradicts": bool(summary.get("contradicts")) or mc.contradicts}
        lines, ok = lines + mc.lines(), ok and not mc.contradicts
        if moving_target_of(certificate).get("off_saddle"):  # issue 18 item 2: off the saddles
            mo = moving_check(ws, certificate, runs=runs, seed=seed, starts=starts,
                              integrator=integrator, law=law, region="off_saddle")
            summary = {**summary, "moving_target_off_saddle": mo.to_dict(),
                       "contradicts": summary["contradicts"] or mo.contradicts}
            lines, ok = lines + mo.lines(), ok and not mo.contradicts
    if not (moving or has_nav):
        if kappas:
            raise ArgumentError("--kappa-scan: the certificate has no conditions.navigation")
        frac = {"uniform": 0.0, "adversarial": 1.0, "mixed": 0.5}[starts]
        cc = cross_check(ws, certificate=certificate, runs=runs, seed=seed,
                         adversarial_fraction=frac, integrator=integrator,
                         law=None if law is None else SimOptions.from_workspace(ws, law=law).law)
        summary, ok = cc.to_dict(), cc.consistent
        lines = summary_lines(cc.monte_carlo.to_dict()) + [
            f"  claims: {', '.join(f'{k} {v}' for k, v in cc.claims.items())}",
            f"  consistent with the certificate: {'yes' if ok else 'NO'}"]
        lines += [f"  {c.kind} (run {c.run}, {c.start_region}): {c.detail}"
                  for c in cc.contradictions[:10]]
    if out is not None:
        written = {"simulation.json": atomic_write_text(
            out / "simulation.json", json.dumps(summary, indent=1, default=str) + "\n"),
            **written}
    return summary, lines, written, ok
