"""The simulated system: the model's generated evaluators plus the workspace's dynamics data.

:func:`build_system` runs the pipeline (channel -> effective workspace -> ModelSpec -> Model) and
compiles the evaluators the simulator needs. Every value of J, beta'_ij, phi and their gradients
comes from code generated from the SymPy model (:mod:`canav_verify.symbolic.codegen`,
:mod:`canav_verify.symbolic.logphi`); nothing here retypes a formula of the paper. The only
geometry written here turns a generated ``beta'_ij`` into a clearance in metres for reporting.

Frames: the model sees the effective workspace centred at the origin; the target dynamics
(eq 3) act on the frame centred at the workspace file's disc (``Prepared.dynamics_offset``
converts); results are reported in the file's frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from canav_verify.channel.snrmap import compute_snr_map
from canav_verify.errors import ArgumentError
from canav_verify.pipeline import prepare
from canav_verify.symbolic.codegen import numpy_evaluator
from canav_verify.symbolic.logphi import LogPhiEvaluator
from canav_verify.workspace import Workspace

__all__ = ["System", "build_system"]


@dataclass(frozen=True)
class System:
    """Everything a run needs, for one workspace and one ``kappa``.

    Attributes
    ----------
    workspace : Workspace
    prepared : canav_verify.pipeline.Prepared
        The pipeline's stages (``effective``, ``spec``, ``model``, frame conversions).
    kappa : float
        Tuning parameter of eq 27 used by :meth:`log_phi`.
    pair_keys : tuple of (int, int)
        Keys of ``beta'_ij`` (robots ``0..N-1``, obstacles ``N..N+M'-1``, boundary ``N+M'``).
    snr_map : object or None
        The channel's SNR map (file frame), ``None`` for a perfect link.
    """

    workspace: Workspace
    prepared: Any
    kappa: float
    pair_keys: tuple
    snr_map: Any = None
    _logphi: Any = field(repr=False, compare=False, default=None)
    _aux: Any = field(repr=False, compare=False, default=None)
    _clear_s: np.ndarray = field(repr=False, compare=False, default=None)
    _clear_sign: np.ndarray = field(repr=False, compare=False, default=None)
    _obstacle_discs: tuple = field(repr=False, compare=False, default=(np.zeros((0, 2)),
                                                                       np.zeros(0)))
    _robot_radii: np.ndarray = field(repr=False, compare=False, default=None)

    # ---- sizes and frames -------------------------------------------------------------------
    @property
    def n_robots(self) -> int:
        """N."""
        return self.workspace.n_robots

    @property
    def dim(self) -> int:
        """2N."""
        return 2 * self.workspace.n_robots

    @property
    def robot_pairs(self) -> tuple:
        """Pair keys ``(i, j)`` with ``j < N``."""
        return tuple(k for k in self.pair_keys if k[1] < self.n_robots)

    @property
    def d_robot_pairs(self) -> np.ndarray:
        """``d_ij`` of eq 15 for :attr:`robot_pairs`."""
        d = self.workspace.pair_distances()
        return np.array([d[k] for k in self.robot_pairs], dtype=float)

    def pair_label(self, key) -> str:
        """A readable name of pair ``key``: robot names, obstacle names, "boundary"."""
        i, j = key
        names = [r.name for r in self.workspace.robots]
        N = self.n_robots
        n_obs = len(self.prepared.effective.obstacles)
        if j < N:
            other = names[j]
        elif j < N + n_obs:
            other = _obstacle_name(self.prepared.effective, j - N)
        else:
            other = "boundary"
        return f"{names[i]}-{other}"

    def to_model(self, points) -> np.ndarray:
        """File frame -> model frame."""
        return self.prepared.to_centred(points)

    def from_model(self, points) -> np.ndarray:
        """Model frame -> file frame."""
        return self.prepared.from_centred(points)

    @property
    def dynamics_offset(self) -> np.ndarray:
        """``x_dynamics = x_model + offset`` (eq 3 acts on the workspace-centred frame)."""
        return np.asarray(self.prepared.dynamics_offset, dtype=float)

    # ---- generated evaluators ---------------------------------------------------------------
    def log_phi(self, q, x, kappa=None):
        """:class:`~canav_verify.symbolic.logphi.LogPhiResult` at ``q`` (batch, 2N), ``x``."""
        return self._logphi(q, x, kappa=self.kappa if kappa is None else kappa)

    def aux(self, q, x) -> dict:
        """``J`` (batch,) and ``beta_terms`` (batch, P) from the generated evaluator.

        Branches of a ``Piecewise`` (e.g. the chord of a ray through an obstacle, eq 12's
        shadowing) are all evaluated by numpy and the unused ones may be NaN: not an error.
        """
        with np.errstate(invalid="ignore"):
            return self._aux(q, x)

    def clearance(self, beta_terms: np.ndarray) -> np.ndarray:
        """Clearances in metres (distance between the discs' edges) from ``beta'_ij``.

        For a pair, ``beta = n^2 - s^2`` with ``s = r_i + r_j`` (eq 7), so the clearance
        ``n - s = beta / (s + sqrt(s^2 + beta))``; for the boundary ``beta = s^2 - n^2`` with
        ``s = R' - r_i``, so ``s - n = beta / (s + sqrt(s^2 - beta))``.
        """
        s, sg = self._clear_s, self._clear_sign
        with np.errstate(invalid="ignore"):
            root = np.sqrt(np.maximum(s * s + sg * beta_terms, 0.0))
        return beta_terms / (s + root)

    def chord_clear(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Whether the straight step ``q0 -> q1`` (batch, 2N) stays in the interior of F'.

        The end point must have every generated ``beta'_ij > 0`` (eqs 8-13), and the segment
        itself must keep every robot's disc off every obstacle disc (real and virtual, ``M'``)
        and off every teammate: for a robot moving from ``p0`` to ``p1`` the closest point of
        the segment to an obstacle centre, and for a pair the closest point of the segment of
        relative positions to 0, must be farther than the radii's sum. (The boundary disc
        ``R'`` is convex: the end points suffice.) A step that jumps across a thin obstacle or a
        teammate, with both end points in F', is thereby refused.
        """
        q0 = np.asarray(q0, dtype=float)
        q1 = np.asarray(q1, dtype=float)
        B = q0.shape[0]
        if B == 0:
            return np.ones(0, dtype=bool)
        with np.errstate(invalid="ignore"):
            ok = np.all(self.aux(q1, np.zeros((B, 2)))["beta_terms"] > 0, axis=1)
        p0, p1 = q0.reshape(B, -1, 2), q1.reshape(B, -1, 2)
        C, rho = self._obstacle_discs
        r = self._robot_radii
        if C.shape[0]:
            ok &= np.all(_segment_distance(p0[:, :, None], p1[:, :, None], C[None, None])
                         > r[None, :, None] + rho[None, None, :], axis=(1, 2))
        for i, j in self.robot_pairs:
            d = _segment_distance(p0[:, i] - p0[:, j], p1[:, i] - p1[:, j], np.zeros(2))
            ok &= d > r[i] + r[j]
        return ok & np.all(np.isfinite(q1), axis=1)

    def robot_distances(self, beta_terms: np.ndarray) -> np.ndarray:
        """``||q_i - q_j||`` for :attr:`robot_pairs` from their ``beta'_ij`` (eq 7)."""
        idx = [self.pair_keys.index(k) for k in self.robot_pairs]
        s = self._clear_s[idx]
        return np.sqrt(np.maximum(beta_terms[:, idx] + s * s, 0.0))

    def snr(self, points_model: np.ndarray) -> np.ndarray | None:
        """SNR (dB) at robot positions given in the model frame, shape (..., 2) -> (...)."""
        if self.snr_map is None:
            return None
        p = self.from_model(points_model)
        return _snr_at(self.snr_map, p)

    @property
    def packet_dropping(self) -> bool:
        """Whether connectivity is lost below the SNR threshold (packet-dropping receivers)."""
        ch = self.workspace.channel
        return bool(ch.enabled and ch.receiver == "packet-dropping" and self.snr_map is not None)

    @property
    def threshold_db(self) -> float:
        """The SNR threshold of eq 10 (dB)."""
        return float(self.workspace.channel.threshold_db)


def _segment_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from ``c`` to the segment ``[a, b]`` (broadcast over leading axes, last = 2)."""
    d = b - a
    w = c - a
    dd = np.sum(d * d, axis=-1)
    s = np.clip(np.sum(w * d, axis=-1) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    e = a + s[..., None] * d - c
    return np.sqrt(np.sum(e * e, axis=-1))


def _obstacle_name(effective, m: int) -> str:
    ob = effective.obstacles[m]
    name = getattr(ob, "name", "") or getattr(ob, "source", "")
    return f"obstacle[{m}]" + (f" ({name})" if name else "")


def _snr_at(snr_map, points: np.ndarray) -> np.ndarray:
    """The channel model's SNR (dB, bilinear random part) at ``points`` (file frame, (..., 2)).

    Points are clamped to the channel grid (robot centres always lie inside it; the clamp only
    guards solver evaluations a hair beyond the workspace disc).
    """
    p = np.asarray(points, dtype=float)
    px = np.clip(p[..., 0], snr_map.x[0], snr_map.x[-1])
    py = np.clip(p[..., 1], snr_map.y[0], snr_map.y[-1])
    return np.asarray(snr_map.snr_at(px, py), dtype=float)


def _compute_snr_map(ws):
    return compute_snr_map(ws)


def build_system(ws: Workspace, *, kappa: float | None = None, prepared=None) -> System:
    """Prepare the model of ``ws`` and compile its evaluators.

    Parameters
    ----------
    ws : Workspace
    kappa : float, optional
        Overrides ``ws.navigation.kappa``.
    prepared : canav_verify.pipeline.Prepared, optional
        Reuse an already prepared pipeline.

    Returns
    -------
    System
    """
    if not isinstance(ws, Workspace):
        raise ArgumentError(f"ws: must be a Workspace, got {type(ws).__name__}")

    k = float(ws.navigation.kappa if kappa is None else kappa)
    if not (math.isfinite(k) and k > 0):
        raise ArgumentError(f"kappa: must be finite and > 0, got {kappa!r}")
    prep = prepare(ws) if prepared is None else prepared
    model = prep.model
    aux = numpy_evaluator(model, ("J", "beta_terms"))
    keys = tuple(aux.keys["beta_terms"])
    N = ws.n_robots
    radii = [float(r.radius) for r in ws.robots]
    obst = [float(o.radius) for o in prep.effective.obstacles]
    R = float(prep.effective.radius)
    s, sign = [], []
    for i, j in keys:
        if j < N:
            s.append(radii[i] + radii[j])
            sign.append(1.0)
        elif j < N + len(obst):
            s.append(radii[i] + obst[j - N])
            sign.append(1.0)
        else:
            s.append(R - radii[i])
            sign.append(-1.0)
    snr_map = None
    if ws.channel.enabled:
        snr_map = getattr(prep, "snr_map", None)
        if snr_map is None:
            snr_map = _compute_snr_map(ws)
    ec = np.asarray(prep.effective.center, dtype=float)
    discs = (np.array([[o.center[0] - ec[0], o.center[1] - ec[1]]
                       for o in prep.effective.obstacles], dtype=float).reshape(-1, 2),
             np.array(obst, dtype=float))
    return System(workspace=ws, prepared=prep, kappa=k, pair_keys=keys, snr_map=snr_map,
                  _logphi=LogPhiEvaluator(model), _aux=aux, _clear_s=np.array(s),
                  _clear_sign=np.array(sign), _obstacle_discs=discs,
                  _robot_radii=np.array(radii, dtype=float))
