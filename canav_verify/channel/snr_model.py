"""The deterministic part of the SNR model, at points and enclosed over grid cells.

SNR at a robot position ``q`` (dB; uplink = downlink, footnote 1 of the paper):

    SNR(q) = P_t + K_PL - 10 n_PL log10(max(||q - q_b||, d_0))       (path loss)
             - sum_k a_k chord_k(q_b, q)                              (shadowing by obstacles)
             + S(q) + F(q)                                            (random parts, optional)
             - N_0

with ``P_t = transmit_power_dbm``, ``N_0 = noise_floor_dbm``, ``d_0 = near_field_m``, ``a_k`` the
obstacles' ``attenuation_db_per_m`` and ``chord_k`` the length of the base-to-robot segment inside
obstacle ``k`` (:mod:`canav_verify.channel.geometry`). The defaults ``n_PL = 3.86`` and
``K_PL = -41.34 dB`` are the measured path loss of the communication-aware robotics literature
(Gonzalez-Ruiz, Ghaffarkhah and Mostofi, J. Robotics 2011). ``S`` and ``F`` live on grid nodes
(:mod:`canav_verify.channel.random_fields`).

Coordinates are the workspace file's frame throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from canav_verify.channel.geometry import (
    ANGLE_MARGIN,
    REL_MARGIN,
    chord_box_bounds,
    chord_length,
    point_box_distance,
    point_box_farthest,
    round_down,
    round_up,
)
from canav_verify.workspace import Workspace

__all__ = ["DeterministicChannel", "CellEnclosure"]

_TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class DeterministicChannel:
    """The deterministic terms of the SNR model, extracted from a :class:`Workspace`.

    Attributes
    ----------
    base : (float, float)
        Base station position ``q_b``.
    constant_db : float
        ``P_t + K_PL - N_0`` (dB), rounded to nearest; its rounding is covered by the margins.
    exponent : float
        ``n_PL``.
    near_field_m : float
        ``d_0``.
    obstacles : tuple of (cx, cy, r, a)
        Obstacle discs and their attenuation (dB/m); only those with ``a > 0`` shadow.
    magnitude_db : float
        ``|P_t| + |K_PL| + |N_0|``, the scale of the rounding of ``constant_db``.
    """

    base: tuple[float, float]
    constant_db: float
    exponent: float
    near_field_m: float
    obstacles: tuple[tuple[float, float, float, float], ...]
    magnitude_db: float

    @classmethod
    def from_workspace(cls, ws: Workspace) -> DeterministicChannel:
        """The deterministic channel of ``ws`` (whether or not ``channel.enabled``)."""
        ch = ws.channel
        pl = ch.path_loss
        return cls(
            base=(float(ws.base_station.position[0]), float(ws.base_station.position[1])),
            constant_db=float(ch.transmit_power_dbm + pl.K_db - ch.noise_floor_dbm
                              - ch.margin_db),  # margin_db: pessimistic, for random terms
            exponent=float(pl.exponent),
            near_field_m=float(pl.near_field_m),
            obstacles=tuple(
                (float(o.center[0]), float(o.center[1]), float(o.radius),
                 float(o.attenuation_db_per_m))
                for o in ws.obstacles
            ),
            magnitude_db=abs(ch.transmit_power_dbm) + abs(pl.K_db) + abs(ch.noise_floor_dbm)
            + ch.margin_db,
        )

    @property
    def shadowing_obstacles(self):
        """The obstacles with a positive attenuation."""
        return tuple(o for o in self.obstacles if o[3] > 0)

    def path_loss_db(self, dist):
        """``10 n_PL log10(max(dist, d_0))`` (dB)."""
        return 10.0 * self.exponent * np.log10(np.maximum(dist, self.near_field_m))

    def snr_db(self, qx, qy):
        """Deterministic SNR (dB) at points ``(qx, qy)`` (broadcast), floating point."""
        qx = np.asarray(qx, dtype=float)
        qy = np.asarray(qy, dtype=float)
        bx, by = self.base
        out = self.constant_db - self.path_loss_db(np.hypot(qx - bx, qy - by))
        for cx, cy, r, a in self.shadowing_obstacles:
            out = out - a * chord_length(bx, by, qx, qy, cx, cy, r)
        return out

    def enclose_cells(self, x, y) -> CellEnclosure:
        """Sound enclosure of the deterministic SNR over every cell of a grid.

        Parameters
        ----------
        x, y : numpy.ndarray
            Node coordinates (increasing), ``nx`` and ``ny`` of them; the cells are
            ``[x[i], x[i+1]] x [y[j], y[j+1]]``, arrays are indexed ``[j, i]``.

        Returns
        -------
        CellEnclosure
            ``lo <= SNR_det(q) <= hi`` for every ``q`` of each closed cell, and the magnitude of
            the terms (for the caller's final rounding margin).

        Notes
        -----
        The distance range ``[rho_lo, rho_hi]`` from ``q_b`` to a box is exact (nearest point,
        farthest corner), widened by :data:`REL_MARGIN`; ``log10`` is monotone, so the path loss
        is enclosed by its values at the two ends. The angular range of the box seen from ``q_b``
        is the arc between its extreme corners (a convex box not containing ``q_b`` subtends less
        than pi), widened by :data:`ANGLE_MARGIN`; the chord is monotone in ``(rho, |phi|)``
        (:func:`~canav_verify.channel.geometry.chord_box_bounds`). A box containing ``q_b``
        (or closer than 1e-9 m to it) gets the whole angle range ``[0, pi]``.
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        bx, by = self.base
        xlo, xhi = x[None, :-1], x[None, 1:]
        ylo, yhi = y[:-1, None], y[1:, None]
        rho_lo = np.maximum(round_down(point_box_distance(bx, by, xlo, xhi, ylo, yhi)), 0.0)
        rho_hi = round_up(point_box_farthest(bx, by, xlo, xhi, ylo, yhi))
        pl_lo = round_down(self.path_loss_db(rho_lo))
        pl_hi = round_up(self.path_loss_db(rho_hi))
        det_lo = self.constant_db - pl_hi
        det_hi = self.constant_db - pl_lo
        magnitude = self.magnitude_db + np.abs(pl_hi)
        obstacles = self.shadowing_obstacles
        if obstacles:
            full = rho_lo <= 1e-9 * (1.0 + abs(bx) + abs(by))
            t_lo, t_hi = _cell_angle_ranges(x, y, bx, by)
            for cx, cy, r, a in obstacles:
                D = float(np.hypot(cx - bx, cy - by))
                tc = float(np.arctan2(cy - by, cx - bx))
                phi_lo, phi_hi = _abs_angle_range(t_lo - tc, t_hi - tc)
                phi_lo = np.where(full, 0.0, phi_lo)
                phi_hi = np.where(full, np.pi, phi_hi)
                c_lo, c_hi = chord_box_bounds(rho_lo, rho_hi, phi_lo, phi_hi, D, r)
                det_lo = det_lo - a * c_hi
                det_hi = det_hi - a * c_lo
                magnitude = magnitude + a * c_hi
        return CellEnclosure(det_lo, det_hi, magnitude)


@dataclass(frozen=True)
class CellEnclosure:
    """Per-cell enclosure of the deterministic SNR, before the final rounding margin.

    ``lo`` and ``hi`` were computed in round-to-nearest arithmetic from outward-widened inputs;
    the few additions that combine them leave an error below ``20 eps magnitude`` that
    :func:`widen` removes with the relative margin :data:`REL_MARGIN`.
    """

    lo: np.ndarray
    hi: np.ndarray
    magnitude: np.ndarray

    def widen(self, extra_lo=0.0, extra_hi=0.0, extra_magnitude=0.0):
        """``[lo + extra_lo, hi + extra_hi]`` widened outward by the relative margin."""
        m = REL_MARGIN * (self.magnitude + extra_magnitude + 1.0)
        lo = np.nextafter(self.lo + extra_lo - m, -np.inf)
        hi = np.nextafter(self.hi + extra_hi + m, np.inf)
        return lo, hi


def _cell_angle_ranges(x, y, bx, by):
    """Arc ``[t_lo, t_hi]`` of directions from ``q_b`` to each cell, widened outward.

    Directions of the corners from one ``atan2`` per node; a cell whose corner angles span more
    than pi straddles the branch cut at +-pi and has its negative angles moved up by 2 pi. (Cells
    containing ``q_b`` are overridden by the caller.)
    """
    theta = np.arctan2(y[:, None] - by, x[None, :] - bx)
    c = np.stack([theta[:-1, :-1], theta[:-1, 1:], theta[1:, :-1], theta[1:, 1:]])
    t_lo = c.min(axis=0)
    t_hi = c.max(axis=0)
    straddle = (t_hi - t_lo) > np.pi
    if straddle.any():
        shifted = np.where(c < 0, c + _TWO_PI, c)
        t_lo = np.where(straddle, shifted.min(axis=0), t_lo)
        t_hi = np.where(straddle, shifted.max(axis=0), t_hi)
    return t_lo - ANGLE_MARGIN, t_hi + ANGLE_MARGIN


def _abs_angle_range(lo, hi):
    """Range of ``|wrap(t)|`` (distance of ``t`` to ``2 pi Z``) for ``t`` in ``[lo, hi]``.

    ``|wrap|`` is piecewise linear with minima 0 at ``2 pi k`` and maxima pi at ``pi + 2 pi k``:
    on an interval without such a point it is monotone, so its range comes from the ends. The
    result is widened by :data:`ANGLE_MARGIN` (covering the subtraction of the obstacle's
    direction and the rounding of ``2 pi``) and clipped to ``[0, pi]``.
    """
    lo = lo - ANGLE_MARGIN
    hi = hi + ANGLE_MARGIN
    has_zero = np.floor(hi / _TWO_PI) >= np.ceil(lo / _TWO_PI)
    has_pi = np.floor((hi - np.pi) / _TWO_PI) >= np.ceil((lo - np.pi) / _TWO_PI)
    d_lo = np.abs(lo - _TWO_PI * np.round(lo / _TWO_PI))
    d_hi = np.abs(hi - _TWO_PI * np.round(hi / _TWO_PI))
    phi_lo = np.where(has_zero, 0.0, np.minimum(d_lo, d_hi))
    phi_hi = np.where(has_pi, np.pi, np.maximum(d_lo, d_hi))
    phi_lo = np.maximum(phi_lo - ANGLE_MARGIN, 0.0)
    phi_hi = np.minimum(phi_hi + ANGLE_MARGIN, np.pi)
    return phi_lo, phi_hi
