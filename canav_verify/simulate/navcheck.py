"""Cross-check of a certificate's navigation-function verdict by Monte Carlo (static target).

``conditions.navigation = {"verdict": "holds" | "fails" | "inconclusive", "kappa", "delta", ...}``
claims that phi (eq 27) at that kappa has no local minimum outside ``F_d(delta)``. With the
target static at its start (``Phi = 0``, ``Q = 0``, a perfect estimate), runs start from
configurations spread through F' (uniform and/or adversarial, :mod:`.starts`) under the
``"psi"`` law (``mu = 100``, capped at 2 m/s; ``law=`` picks another): all three laws share the
paper's directions and critical points (:mod:`.control`), so a run ends at a local minimum of
phi under one exactly when it does under the paper's law; psi is the one whose speed is not
crushed by either of phi's plateaus (near 1 where ``J^kappa >> beta'``, near 0 where
``beta' >> J^kappa``, which the scheduled law still feels at small kappa). Every run that does not end with ``J < delta`` is reported with its end
point; it is a *local minimum* when ``||grad psi||`` is small and the finite-difference Hessian
of ``psi = ln J - ln(beta')/kappa`` (phi is increasing in psi) is positive definite there. Such
a witness contradicts a ``holds`` verdict. This is sampling: it can refute, never prove.

``kappa_scan``: the same starts at each kappa; the empirical threshold is the largest scanned
kappa at which some run ends at a spurious local minimum.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from canav_verify.errors import ArgumentError
from canav_verify.simulate.control import ControlLaw
from canav_verify.simulate.crosscheck import certified_T
from canav_verify.simulate.metrics import _num
from canav_verify.simulate.montecarlo import monte_carlo
from canav_verify.simulate.starts import sample_starts
from canav_verify.simulate.system import build_system
from canav_verify.workspace import Workspace

__all__ = ["EndPoint", "ScanPoint", "NavigationCheck", "navigation_check",
           "workspace_differences", "plot_kappa_scan"]

CHECK_LAW = ControlLaw("psi", log10_mu=2.0, v_max=2.0)
"""The default law of the check (the paper's directions, no plateau)."""

GRAD_TOL = 1e-4
"""``||grad psi||`` (1/m) below which an end point is a critical-point candidate."""


def workspace_differences(ws: Workspace, certificate: dict) -> list[str]:
    """Dotted names of the fields where the certificate's embedded workspace differs from
    ``ws`` (``[simulation]`` is not certified and is ignored)."""
    echo = certificate.get("workspace")
    if not isinstance(echo, dict):
        raise ArgumentError("certificate.workspace: missing (not a certificate?)")
    try:
        theirs = Workspace.from_dict(echo).to_dict()
    except Exception as exc:  # noqa: BLE001 - any invalid echo is a bad certificate
        raise ArgumentError(f"certificate.workspace: not a valid workspace ({exc})") from None
    mine = ws.to_dict()
    out: list[str] = []
    _diff(mine, theirs, "", out)
    return [d for d in out if not d.startswith("simulation")]


def _diff(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            _diff(a.get(k), b.get(k), f"{path}.{k}" if path else str(k), out)
    elif isinstance(a, list | tuple) and isinstance(b, list | tuple) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _diff(x, y, f"{path}[{i}]", out)
    elif a != b:
        out.append(path)


@dataclass(frozen=True)
class EndPoint:
    """A run that did not end with ``J < delta`` (file frame; for a local minimum,
    ``final_q`` is the minimum the run's end point was polished onto by Newton steps)."""

    run: int
    start_label: str
    q0: list
    final_q: list
    J: float
    grad_psi_norm: float
    hessian_min_eig: float
    kind: str  # "local-minimum" or "not-converged"

    def to_dict(self) -> dict[str, Any]:
        """JSON types."""
        return {k: (_num(v) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class ScanPoint:
    """One kappa of the scan: how many runs ended at a spurious local minimum."""

    kappa: float
    runs: int
    reached: int
    local_minima: int

    def to_dict(self) -> dict[str, Any]:
        """JSON types."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class NavigationCheck:
    """Result of :func:`navigation_check`."""

    verdict: str
    kappa: float
    delta: float
    law: str
    runs: int
    reached: int
    endpoints: tuple
    scan: tuple = ()
    certified_bracket: tuple | None = None
    paper_T: float | None = None

    @property
    def fraction_reached(self) -> float:
        """Fraction of runs ending with ``J < delta``."""
        return self.reached / max(self.runs, 1)

    @property
    def local_minima(self) -> tuple:
        """End points that are spurious local minima."""
        return tuple(e for e in self.endpoints if e.kind == "local-minimum")

    @property
    def contradicts(self) -> bool:
        """A spurious local minimum found while the certificate says ``holds``."""
        return self.verdict == "holds" and bool(self.local_minima)

    @property
    def empirical_threshold(self) -> float | None:
        """Largest scanned kappa at which some run ended at a spurious local minimum."""
        ks = [s.kappa for s in self.scan if s.local_minima]
        return max(ks) if ks else None

    def to_dict(self) -> dict[str, Any]:
        """JSON types."""
        return {"verdict": self.verdict, "kappa": self.kappa, "delta": self.delta,
                "law": self.law, "runs": self.runs, "reached_J_below_delta": self.reached,
                "fraction_reached": self.fraction_reached, "contradicts": self.contradicts,
                "endpoints": [e.to_dict() for e in self.endpoints],
                "kappa_scan": [s.to_dict() for s in self.scan],
                "empirical_threshold": self.empirical_threshold,
                "certified_kappa_bracket": (None if self.certified_bracket is None
                                            else list(self.certified_bracket)),
                "paper_T": self.paper_T}

    def lines(self) -> list[str]:
        """A compact summary for the command line."""
        out = [f"navigation verdict {self.verdict!r} at kappa = {self.kappa:g}, delta = "
               f"{self.delta:g}; static target, law {self.law}",
               f"  ended with J < delta   {self.reached} / {self.runs} "
               f"({100 * self.fraction_reached:.1f} %)"]
        for e in self.endpoints[:10]:
            pts = ", ".join(f"({p[0]:.3g}, {p[1]:.3g})" for p in e.final_q)
            out.append(f"  run {e.run} ({e.start_label}): {e.kind} at {pts}, J = {e.J:.3g}, "
                       f"||grad psi|| = {e.grad_psi_norm:.2g}, min Hessian eig = "
                       f"{e.hessian_min_eig:.2g}")
        if len(self.endpoints) > 10:
            out.append(f"  ... {len(self.endpoints) - 10} more (see simulation.json)")
        for s in self.scan:
            out.append(f"  kappa {s.kappa:<10g} local minima {s.local_minima:>4} / {s.runs}, "
                       f"J < delta {s.reached}")
        if self.scan:
            thr = self.empirical_threshold
            out.append(f"  empirical threshold: {'none found' if thr is None else f'{thr:g}'}; "
                       f"certified kappa bracket: {self.certified_bracket}; paper's T: "
                       f"{self.paper_T}")
        if self.contradicts:
            m = self.local_minima[0]
            out.append(f"CONTRADICTION: the certificate says the navigation conditions hold at "
                       f"kappa = {self.kappa:g}, but run {m.run} ends at a spurious local "
                       f"minimum outside F_d (J = {m.J:.3g} >= delta = {self.delta:g}) at "
                       f"{m.final_q}")
        return out


def _static(ws: Workspace, kappa: float, delta: float) -> Workspace:
    d = ws.to_dict()
    d["navigation"] = {**{k: v for k, v in d["navigation"].items() if v is not None},
                       "kappa": kappa}
    d["certification"] = {**d["certification"], "delta": delta}
    d["target"] = {**d["target"], "Phi": [[0.0, 0.0], [0.0, 0.0]], "Q": [[0.0, 0.0], [0.0, 0.0]]}
    d["simulation"] = {**d["simulation"], "estimate": "perfect"}
    return Workspace.from_dict(d)


def _psi(system, q, x):
    out = system.aux(q, np.broadcast_to(x, (q.shape[0], 2)))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(out["J"]) - np.sum(np.log(out["beta_terms"]), axis=1) / system.kappa


def _grad_hess(system, q: np.ndarray, x: np.ndarray, h: float = 1e-4):
    """Gradient and Hessian of psi at ``q`` (model frame, (2N,)) by central differences."""
    n = q.size
    E = np.eye(n) * h
    pts = [q + E[i] for i in range(n)] + [q - E[i] for i in range(n)]
    pp = [q + E[i] + E[j] for i in range(n) for j in range(n)]
    pm = [q + E[i] - E[j] for i in range(n) for j in range(n)]
    mp = [q - E[i] + E[j] for i in range(n) for j in range(n)]
    mm = [q - E[i] - E[j] for i in range(n) for j in range(n)]
    v = _psi(system, np.array(pts + pp + pm + mp + mm), x)
    g = (v[:n] - v[n:2 * n]) / (2 * h)
    k = 2 * n
    blocks = [v[k + b * n * n:k + (b + 1) * n * n].reshape(n, n) for b in range(4)]
    H = (blocks[0] - blocks[1] - blocks[2] + blocks[3]) / (4 * h * h)
    return g, 0.5 * (H + H.T)


def local_minimum_test(system, q: np.ndarray, x: np.ndarray, *, newton: int = 8):
    """``(q*, ||grad psi(q*)||, smallest Hessian eigenvalue at q*)``.

    ``q*`` is ``q`` polished by at most ``newton`` Newton steps on psi (each at most 0.5 m,
    only while the Hessian is positive definite and the step stays in F): a run that stopped
    short of a minimum is carried onto it, so that the witness is the minimum itself.
    """
    q = np.asarray(q, dtype=float)
    for _ in range(newton + 1):
        g, H = _grad_hess(system, q, x)
        if not (np.all(np.isfinite(g)) and np.all(np.isfinite(H))):
            return q, float(np.linalg.norm(g)), math.nan
        eig = float(np.min(np.linalg.eigvalsh(H)))
        gn = float(np.linalg.norm(g))
        if eig <= 0 or gn < 1e-3 * GRAD_TOL:
            break
        step = np.linalg.solve(H, g)
        nrm = float(np.linalg.norm(step))
        if nrm > 0.5:
            step *= 0.5 / nrm
        qn = q - step
        xb = np.broadcast_to(x, (1, 2))
        if not np.all(system.aux(qn[None], xb)["beta_terms"] > 0):
            break
        q = qn
    return q, gn, eig


def _endpoints(system, res, labels, delta):
    x = system.to_model(system.workspace.target.start)
    out = []
    for k, r in enumerate(res.runs):
        if r.final_J < delta:
            continue
        qm = system.to_model(np.array(r.final_q)).ravel()
        qs, gn, eig = local_minimum_test(system, qm, x)
        J = float(system.aux(qs[None], x[None])["J"][0])
        kind = ("local-minimum" if (gn < GRAD_TOL and eig > 0 and J >= delta)
                else "not-converged")
        fq = system.from_model(qs.reshape(-1, 2)).tolist() if kind == "local-minimum" \
            else r.final_q
        out.append(EndPoint(run=k, start_label=labels[k], q0=r.q0, final_q=fq,
                            J=J if kind == "local-minimum" else float(r.final_J),
                            grad_psi_norm=gn, hessian_min_eig=eig, kind=kind))
    return tuple(out)


def _bracket(nav: dict):
    for lo, hi in (("kappa_lower", "kappa_upper"), ("kappa_lo", "kappa_hi")):
        if isinstance(nav.get(lo), int | float) and isinstance(nav.get(hi), int | float):
            return (float(nav[lo]), float(nav[hi]))
    b = nav.get("kappa_bracket") or nav.get("bracket")
    if isinstance(b, list | tuple) and len(b) == 2 and all(isinstance(v, int | float) for v in b):
        return (float(b[0]), float(b[1]))
    if isinstance(b, dict) and all(isinstance(b.get(k), int | float) for k in ("lower", "upper")):
        return (float(b["lower"]), float(b["upper"]))
    return None


def navigation_check(ws: Workspace, certificate: dict, *, runs: int = 200, seed: int = 0,
                     starts: str = "mixed", integrator: str = "rk4", law: str | None = None,
                     kappa_scan=None, t_final: float | None = None) -> NavigationCheck:
    """Monte Carlo check of ``certificate["conditions"]["navigation"]`` (see the module).

    Parameters
    ----------
    ws : Workspace
        Must equal the certificate's embedded workspace (checked by the caller with
        :func:`workspace_differences`).
    certificate : dict
    runs, seed : int
    starts : {"uniform", "adversarial", "mixed"}
    integrator : {"rk4", "adaptive"}
    law : str, optional
        ``"paper"``, ``"scheduled"`` or ``"psi"`` with the workspace's gains (default:
        :data:`CHECK_LAW`).
    kappa_scan : sequence of float, optional
    t_final : float, optional
    """
    nav = (certificate.get("conditions") or {}).get("navigation")
    if not isinstance(nav, dict):
        raise ArgumentError("certificate.conditions.navigation: missing")
    verdict = nav.get("verdict")
    if verdict not in ("holds", "fails", "inconclusive"):
        raise ArgumentError(f"certificate.conditions.navigation.verdict: must be 'holds', "
                            f"'fails' or 'inconclusive', got {verdict!r}")
    kappa, delta = nav.get("kappa", ws.navigation.kappa), nav.get("delta",
                                                                  ws.certification.delta)
    for name, v in (("kappa", kappa), ("delta", delta)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not (
                math.isfinite(v) and v > 0):
            raise ArgumentError(f"certificate.conditions.navigation.{name}: must be a finite "
                                f"number > 0, got {v!r}")
    if starts not in ("uniform", "adversarial", "mixed"):
        raise ArgumentError(f"starts: the check needs starts spread through F' (uniform, "
                            f"adversarial or mixed), got {starts!r}")
    wss = _static(ws, float(kappa), float(delta))
    system = build_system(wss)
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(0, 5)))
    q0, labels = sample_starts(system, int(runs), rng=rng, kind=starts)
    given = system.from_model(q0.reshape(q0.shape[0], -1, 2))
    over = {"delta": float(delta), "law": CHECK_LAW if law is None else law}
    if t_final is not None:
        over["t_final"] = float(t_final)

    def run_at(sysk):
        res = monte_carlo(sysk, starts=given, seed=seed, integrator=integrator, store=False,
                          **over)
        return res, _endpoints(sysk, res, labels, float(delta))

    done = {}

    def at(k):  # the certificate's kappa is simulated once even when it is also scanned
        if k not in done:
            done[k] = run_at(system if k == float(kappa) else dataclasses.replace(system,
                                                                                  kappa=k))
        return done[k]

    res, ends = at(float(kappa))
    scan = []
    for k in kappa_scan or ():
        rk, ek = at(float(k))
        scan.append(ScanPoint(kappa=float(k), runs=rk.n_runs,
                              reached=sum(r.final_J < delta for r in rk.runs),
                              local_minima=sum(e.kind == "local-minimum" for e in ek)))
    return NavigationCheck(
        verdict=verdict, kappa=float(kappa), delta=float(delta),
        law=res.runs[0].law if res.runs else "", runs=res.n_runs,
        reached=sum(r.final_J < delta for r in res.runs), endpoints=ends, scan=tuple(scan),
        certified_bracket=_bracket(nav), paper_T=certified_T(certificate))


def plot_kappa_scan(check: NavigationCheck) -> Figure:
    """Fraction of runs ending at a spurious local minimum against kappa, with the empirical
    threshold, the certified kappa bracket and the paper's T (Lemma 4) when known."""
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ks = [s.kappa for s in check.scan]
    fr = [s.local_minima / max(s.runs, 1) for s in check.scan]
    ax.plot(ks, fr, marker="o", color="tab:blue", label="runs ending at a spurious local min")
    thr = check.empirical_threshold
    if thr is not None:
        ax.axvline(thr, color="tab:red", ls="--", label=f"empirical threshold {thr:g}")
    if check.certified_bracket is not None:
        lo, hi = check.certified_bracket
        ax.axvspan(lo, hi, color="tab:green", alpha=0.2,
                   label=f"certified kappa bracket [{lo:g}, {hi:g}]")
    if check.paper_T is not None:
        ax.axvline(check.paper_T, color="black", ls=":", label=f"paper's T = {check.paper_T:.4g}")
    ax.axvline(check.kappa, color="0.4", lw=0.8, label=f"certificate's kappa {check.kappa:g}")
    ax.set_xscale("log")
    ax.set_xlabel("kappa")
    ax.set_ylabel("fraction of runs")
    ax.set_ylim(-0.03, 1.03)
    ax.set_title(f"kappa scan: {check.scan[0].runs if check.scan else 0} starts per kappa, "
                 "static target", fontsize=10)
    ax.legend(fontsize=9, loc="upper right")
    return fig
