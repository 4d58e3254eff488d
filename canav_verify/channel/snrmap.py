"""The SNR map: the model on a grid, and a sound safe / unsafe / undecided label per cell.

The grid covers the bounding square of the workspace disc with square cells of side
``channel.grid_resolution_m``. The random parts are sampled at the nodes; the deterministic part
is a closed form everywhere. A cell is

* ``SAFE`` when ``SNR >= threshold_db`` is proven at every point of the closed cell,
* ``UNSAFE`` when ``SNR < threshold_db`` is proven at every point,
* ``UNDECIDED`` otherwise (counted as unsafe downstream),
* ``OUTSIDE`` when it does not meet the closed workspace disc.

The proof: the deterministic part is enclosed over the cell
(:meth:`DeterministicChannel.enclose_cells`), and the bilinear random part lies between the
minimum and the maximum of its four corner values (it is a convex combination of them).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from canav_verify.channel.geometry import point_box_distance
from canav_verify.channel.random_fields import EmbeddingInfo, rician_fading_db, shadowing_field
from canav_verify.channel.snr_model import DeterministicChannel
from canav_verify.errors import ArgumentError
from canav_verify.workspace import Workspace

__all__ = ["SAFE", "UNSAFE", "UNDECIDED", "OUTSIDE", "SnrMap", "compute_snr_map", "grid_nodes"]

SAFE, UNSAFE, UNDECIDED, OUTSIDE = 0, 1, 2, -1


def _frozen(a) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


def grid_nodes(ws: Workspace, resolution: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Node coordinates ``x``, ``y`` of the channel grid of ``ws``.

    ``n = ceil(2 R / h)`` cells per axis, centred on the workspace centre, so the grid covers the
    workspace disc (up to 1e-9 of a cell, which the effective radius accounts for).
    """
    h = float(ws.channel.grid_resolution_m if resolution is None else resolution)
    if not h > 0:
        raise ArgumentError(f"resolution: must be > 0, got {h}")
    R = float(ws.workspace.radius)
    n = max(int(np.ceil(2.0 * R / h - 1e-9)), 1)
    cx, cy = (float(v) for v in ws.workspace.center)
    k = np.arange(n + 1) * h
    return (cx - n * h / 2.0) + k, (cy - n * h / 2.0) + k


@dataclass(frozen=True, eq=False)
class SnrMap:
    """The SNR model of a workspace on its grid (arrays read-only, indexed ``[iy, ix]``).

    Attributes
    ----------
    x, y : numpy.ndarray
        Node coordinates (m, file frame), increasing.
    values : numpy.ndarray, shape (ny, nx)
        SNR (dB) at the nodes: deterministic + random.
    deterministic : numpy.ndarray, shape (ny, nx)
        Path loss and obstacle shadowing part at the nodes (dB).
    shadowing, fading : numpy.ndarray, shape (ny, nx)
        Random parts at the nodes (dB), zeros when disabled.
    cell_lo, cell_hi : numpy.ndarray, shape (ny-1, nx-1)
        Sound enclosure of the SNR over each closed cell.
    det_lo, det_hi : numpy.ndarray, shape (ny-1, nx-1)
        Sound enclosure of the deterministic part alone.
    cell_state : numpy.ndarray of int8, shape (ny-1, nx-1)
        ``SAFE`` (0), ``UNSAFE`` (1), ``UNDECIDED`` (2) or ``OUTSIDE`` (-1).
    threshold_db : float
        ``channel.threshold_db``.
    enabled : bool
        ``channel.enabled``; when false the link is perfect: values are ``+inf``, every cell in
        the workspace is safe.
    channel : DeterministicChannel
        The deterministic terms (to evaluate the model anywhere).
    center, radius :
        The workspace disc.
    embedding : EmbeddingInfo or None
        Diagnostics of the shadowing sampler.
    """

    x: np.ndarray
    y: np.ndarray
    values: np.ndarray
    deterministic: np.ndarray
    shadowing: np.ndarray
    fading: np.ndarray
    cell_lo: np.ndarray
    cell_hi: np.ndarray
    det_lo: np.ndarray
    det_hi: np.ndarray
    cell_state: np.ndarray
    threshold_db: float
    enabled: bool
    channel: DeterministicChannel
    center: tuple[float, float]
    radius: float
    embedding: EmbeddingInfo | None = field(default=None)

    @property
    def resolution(self) -> float:
        """Node spacing (m)."""
        return float(self.x[1] - self.x[0])

    @property
    def shape(self) -> tuple[int, int]:
        """Number of cells ``(ny - 1, nx - 1)``."""
        return self.cell_state.shape

    @property
    def random(self) -> np.ndarray:
        """``shadowing + fading`` at the nodes (dB)."""
        return self.shadowing + self.fading

    def counts(self) -> dict[str, int]:
        """Number of cells per state."""
        s = self.cell_state
        return {
            "safe": int((s == SAFE).sum()),
            "unsafe": int((s == UNSAFE).sum()),
            "undecided": int((s == UNDECIDED).sum()),
            "outside": int((s == OUTSIDE).sum()),
        }

    def cell_bounds(self):
        """Broadcastable ``xlo, xhi, ylo, yhi`` of the cells."""
        return self.x[None, :-1], self.x[None, 1:], self.y[:-1, None], self.y[1:, None]

    def random_at(self, qx, qy):
        """Bilinear interpolant of the random part at points inside the grid.

        Raises
        ------
        ArgumentError
            A point lies outside the grid.
        """
        qx = np.asarray(qx, dtype=float)
        qy = np.asarray(qy, dtype=float)
        qx, qy = np.broadcast_arrays(qx, qy)
        x, y = self.x, self.y
        if np.any((qx < x[0]) | (qx > x[-1]) | (qy < y[0]) | (qy > y[-1])) or np.any(
            ~np.isfinite(qx) | ~np.isfinite(qy)
        ):
            raise ArgumentError("points: outside the channel grid")
        rnd = self.random
        ix = np.clip(np.searchsorted(x, qx, side="right") - 1, 0, x.size - 2)
        iy = np.clip(np.searchsorted(y, qy, side="right") - 1, 0, y.size - 2)
        tx = (qx - x[ix]) / (x[ix + 1] - x[ix])
        ty = (qy - y[iy]) / (y[iy + 1] - y[iy])
        v00, v01 = rnd[iy, ix], rnd[iy, ix + 1]
        v10, v11 = rnd[iy + 1, ix], rnd[iy + 1, ix + 1]
        return (1 - ty) * ((1 - tx) * v00 + tx * v01) + ty * ((1 - tx) * v10 + tx * v11)

    def snr_at(self, qx, qy):
        """The model's SNR (dB) at arbitrary points of the grid (``+inf`` if disabled)."""
        if not self.enabled:
            return np.full(np.broadcast(np.asarray(qx), np.asarray(qy)).shape, np.inf)
        return self.channel.snr_db(qx, qy) + self.random_at(qx, qy)


def compute_snr_map(ws: Workspace, *, resolution: float | None = None) -> SnrMap:
    """Compute the SNR map of a workspace and classify its cells soundly.

    Parameters
    ----------
    ws : Workspace
        The validated workspace (``ws.channel`` gives the model and the seeds).
    resolution : float, optional
        Override ``channel.grid_resolution_m`` (m), e.g. for benchmarks.

    Returns
    -------
    SnrMap
    """
    ch = ws.channel
    x, y = grid_nodes(ws, resolution)
    ny, nx = y.size, x.size
    det = DeterministicChannel.from_workspace(ws)
    cx, cy = (float(v) for v in ws.workspace.center)
    R = float(ws.workspace.radius)
    xlo, xhi, ylo, yhi = x[None, :-1], x[None, 1:], y[:-1, None], y[1:, None]
    outside = point_box_distance(cx, cy, xlo, xhi, ylo, yhi) > R
    zeros = np.zeros((ny, nx))
    common = dict(x=x, y=y, threshold_db=float(ch.threshold_db), channel=det,
                  center=(cx, cy), radius=R)
    if not ch.enabled:
        inf_n = np.full((ny, nx), np.inf)
        inf_c = np.full((ny - 1, nx - 1), np.inf)
        state = np.where(outside, OUTSIDE, SAFE).astype(np.int8)
        return SnrMap(values=_frozen(inf_n), deterministic=_frozen(inf_n),
                      shadowing=_frozen(zeros), fading=_frozen(zeros), cell_lo=_frozen(inf_c),
                      cell_hi=_frozen(inf_c), det_lo=_frozen(inf_c), det_hi=_frozen(inf_c),
                      cell_state=_frozen(state), enabled=False, **common)
    h = float(x[1] - x[0])
    embedding = None
    shadow = zeros
    if ch.shadowing.enabled:
        shadow, embedding = shadowing_field(
            (ny, nx), h, variance=ch.shadowing.variance_db2,
            decorrelation=ch.shadowing.decorrelation_m, seed=ch.shadowing.seed)
    fading = zeros
    if ch.fading.enabled:
        fading = rician_fading_db((ny, nx), k_factor=ch.fading.rician_k, seed=ch.fading.seed)
    rnd = shadow + fading
    det_nodes = det.snr_db(x[None, :], y[:, None])
    enc = det.enclose_cells(x, y)
    corners = np.stack([rnd[:-1, :-1], rnd[:-1, 1:], rnd[1:, :-1], rnd[1:, 1:]])
    r_min = corners.min(axis=0)
    r_max = corners.max(axis=0)
    det_lo, det_hi = enc.widen()
    lo, hi = enc.widen(r_min, r_max, np.maximum(np.abs(r_min), np.abs(r_max)))
    thr = float(ch.threshold_db)
    state = np.where(lo >= thr, SAFE, np.where(hi < thr, UNSAFE, UNDECIDED))
    state = np.where(outside, OUTSIDE, state).astype(np.int8)
    return SnrMap(values=_frozen(det_nodes + rnd), deterministic=_frozen(det_nodes),
                  shadowing=_frozen(shadow), fading=_frozen(fading), cell_lo=_frozen(lo),
                  cell_hi=_frozen(hi), det_lo=_frozen(det_lo), det_hi=_frozen(det_hi),
                  cell_state=_frozen(state), enabled=True, embedding=embedding, **common)

