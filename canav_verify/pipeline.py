"""From a workspace file to the model the mathematics sees (DESIGN section 1).

``Workspace -> channel -> effective workspace (real + virtual obstacles, R') -> ModelSpec -> Model``.
The model's frame is the effective workspace disc centred at the origin, as in the paper.
:class:`Prepared` holds every stage and translates points between the file's frame and the
model's frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from canav_verify.channel import effective_workspace
from canav_verify.channel.comm_noise import sigma2_for_spec
from canav_verify.errors import CanavError
from canav_verify.symbolic.model import build_model
from canav_verify.symbolic.spec import ModelSpec
from canav_verify.workspace import Workspace

__all__ = ["Prepared", "prepare", "model_spec_for"]


def _effective(ws: Workspace):
    return effective_workspace(ws)


def model_spec_for(ws: Workspace, effective) -> Any:
    """The :class:`~canav_verify.symbolic.spec.ModelSpec` of an effective workspace.

    Coordinates are translated to the effective workspace's centre. Numbers are passed as the
    doubles of the file (the spec turns each into the shortest decimal it stands for).
    """
    c = np.asarray(effective.center, dtype=float)
    obstacles = tuple(
        (float(o.center[0] - c[0]), float(o.center[1] - c[1]), float(o.radius))
        for o in effective.obstacles
    )
    receiver = ws.channel.receiver if ws.channel.enabled else "packet-dropping"
    sigma2 = None
    if receiver == "communication-noise":
        if not np.allclose(c, ws.workspace.center, rtol=0, atol=0):
            raise CanavError("channel: a communication-noise receiver needs the effective "
                             "workspace centred at the workspace centre")
        sigma2 = sigma2_for_spec(ws)
    return ModelSpec(
        n_robots=ws.n_robots,
        robot_radii=tuple(r.radius for r in ws.robots),
        obstacles=obstacles,
        R=float(effective.radius),
        r_s=ws.sensing.r_s,
        nu=ws.objective.nu,
        d=ws.pair_distances() or 1.0,
        receiver=receiver,
        alpha=ws.sensing.alpha,
        sigma2=sigma2,
    )


@dataclass(frozen=True)
class Prepared:
    """Every stage of the pipeline for one workspace.

    Attributes
    ----------
    workspace : Workspace
        The validated input.
    effective : object
        The effective workspace after the channel step (``center``, ``radius`` = R',
        ``obstacles`` = the M' discs, ``to_dict()``).
    spec : ModelSpec
        The model's input, centred at the effective workspace's centre.
    """

    workspace: Workspace
    effective: Any
    spec: Any

    @cached_property
    def model(self):
        """The SymPy model (built once)."""
        return build_model(self.spec)

    @property
    def center(self) -> np.ndarray:
        """Centre of the model's frame, in the file's frame."""
        return np.asarray(self.effective.center, dtype=float)

    @property
    def dynamics_offset(self) -> np.ndarray:
        """Model frame minus dynamics frame: ``x_dyn = x_model + offset`` (eq 3 acts on the
        workspace-centred frame)."""
        return self.center - np.asarray(self.workspace.workspace.center, dtype=float)

    def to_centred(self, points) -> np.ndarray:
        """File frame -> model frame."""
        return np.asarray(points, dtype=float) - self.center

    def from_centred(self, points) -> np.ndarray:
        """Model frame -> file frame."""
        return np.asarray(points, dtype=float) + self.center


def prepare(ws: Workspace) -> Prepared:
    """Run the channel step and build the model's input for ``ws``.

    Raises
    ------
    InfeasibleWorkspaceError
        When no feasible effective workspace remains after the channel step.
    """
    eff = _effective(ws)
    return Prepared(ws, eff, model_spec_for(ws, eff))
