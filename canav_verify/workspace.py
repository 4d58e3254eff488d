"""The problem: frozen, validated models of a workspace file (DESIGN section 3.1).

A workspace file (TOML, or JSON with the same structure) describes one deployment: the workspace
disc, the robots, the obstacles, the base station and its radio channel, the target and its
dynamics, and the gains whose convergence guarantees are to be certified. Everything is validated
on construction; a bad value raises :class:`~canav_verify.errors.WorkspaceError` whose message names
the field, e.g. ``robots[1].radius: must be > 0, got -2``.

Coordinates in the file are metres in the file's own frame. The paper's mathematics sees the
workspace disc centred at the origin: :meth:`Workspace.to_centred` and
:meth:`Workspace.from_centred` translate between the two frames (the target dynamics
``xdot = Phi x + w``, eq 3, act on centred coordinates).
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from canav_verify._input import (
    MAX_NAME,
    MAX_STRING,
    InputError,
    parse_json,
    parse_toml,
    read_text,
)
from canav_verify.errors import WorkspaceError

__all__ = [
    "Workspace",
    "load_workspace",
    "loads_workspace",
    "workspace_json_schema",
]

# strict numbers: a boolean or a string is not a number (issue 19); an integer is a float
Finite = Annotated[float, Field(strict=True, allow_inf_nan=False)]
Positive = Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(strict=True, ge=0, allow_inf_nan=False)]
Count = Annotated[int, Field(strict=True, gt=0)]
Seed = Annotated[int, Field(strict=True, ge=0)]
Name = Annotated[str, Field(max_length=MAX_NAME)]
Text = Annotated[str, Field(max_length=MAX_STRING)]
Point = tuple[Finite, Finite]
Matrix2 = tuple[tuple[Finite, Finite], tuple[Finite, Finite]]


def _geometry_error(field: str, message: str) -> PydanticCustomError:
    """A cross-field error that keeps the name of the field it is about."""
    return PydanticCustomError("canav_geometry", "{message}", {"field": field, "message": message})


def _dist(a, b) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _fmt(v: float) -> str:
    return f"{v:g}"


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Disc(_Frozen):
    """A disc: ``center`` (m) and ``radius`` (m, > 0)."""

    center: Point
    radius: Positive


class Robot(_Frozen):
    """A disc-shaped holonomic robot (eq 1, eq 2)."""

    name: Name = Field(min_length=1)
    radius: Positive
    start: Point


class Obstacle(_Frozen):
    """A stationary disc-shaped obstacle (eq 1) and its radio shadowing.

    ``attenuation_db_per_m`` is the deterministic shadowing loss per metre of the base-to-robot
    segment that lies inside the disc (the paper's "exponential attenuation when travelling
    through the obstacles").
    """

    name: Name = ""
    center: Point
    radius: Positive
    attenuation_db_per_m: NonNegative = 0.0


class BaseStation(_Frozen):
    """The base station that computes the control law and relays the radio link."""

    position: Point


class Target(_Frozen):
    """The point target ``xdot = Phi x + w`` (eq 3), ``Q = E[w w^T]``.

    ``region`` is the disc of target positions for which the conditions are certified
    ("for all x"); ``start`` must lie in it.
    """

    start: Point
    Phi: Matrix2 = ((0.0, 0.0), (0.0, 0.0))
    Q: Matrix2 = ((0.0, 0.0), (0.0, 0.0))
    region: Disc

    @field_validator("Q")
    @classmethod
    def _q_psd(cls, q):
        if q[0][1] != q[1][0]:
            raise ValueError(f"must be symmetric, got {[list(r) for r in q]}")
        eig = np.linalg.eigvalsh(np.array(q, dtype=float))
        if eig.min() < -1e-12 * max(1.0, abs(eig).max()):
            raise ValueError(f"must be positive semidefinite, smallest eigenvalue {eig.min():g}")
        return q

    @property
    def sigma_max_Phi(self) -> float:
        """Largest singular value of ``Phi`` (Lemma 6)."""
        return float(np.linalg.svd(np.array(self.Phi, dtype=float), compute_uv=False)[0])


class Sensing(_Frozen):
    """Sensing model of eq 5: ``R_j = alpha (||q_j - x|| - r_s)^2 I``."""

    alpha: Positive = 0.01
    r_s: Positive = 5.0


class PairDistance(_Frozen):
    """One entry of a per-pair table of ``d_ij`` (eq 15)."""

    robots: tuple[Name, Name]
    value: Positive


class Objective(_Frozen):
    """Objective function gains (eqs 14-15): ``nu`` and ``d`` (one value or a per-pair table)."""

    nu: Positive = 10.0
    d: Positive | list[PairDistance] = 8.0


class Navigation(_Frozen):
    """Navigation function gains: ``kappa`` (eq 27) and ``mu`` (``u = -mu grad phi``).

    Give ``mu`` or ``log10_mu`` (certified gains often need ``mu`` far beyond double range).
    """

    kappa: Positive
    mu: Positive | None = None
    log10_mu: Finite | None = None

    @model_validator(mode="after")
    def _one_mu(self):
        if (self.mu is None) == (self.log10_mu is None):
            raise _geometry_error("navigation.mu", "give exactly one of mu or log10_mu")
        return self

    @property
    def log10_mu_value(self) -> float:
        """``log10(mu)`` whichever way it was given."""
        return self.log10_mu if self.log10_mu is not None else math.log10(self.mu)


class Certification(_Frozen):
    """The regions' parameters ``delta`` (eq 22) and ``epsilon`` (eq 21) and the engine budgets."""

    delta: Positive
    epsilon: Positive
    # issue 16 (brackets): the box budget decides; budget_s is a safety cap far above a run
    budget_s: Positive = 1800.0
    gap: Positive = 1e-3
    max_boxes: Count = 200_000
    seed: Seed = 0
    navigation_max_boxes: Count = 300_000
    navigation_budget_s: Positive = 600.0


class PathLoss(_Frozen):
    """Distance-dependent path loss: received power ``K_db - 10 exponent log10(dist)`` (dBm).

    Defaults are the measured channel of the communication-aware robotics literature
    (``n_PL = 3.86``, ``K_PL = -41.34 dB``); ``near_field_m`` clamps the distance from below.
    """

    K_db: Finite = -41.34
    exponent: Positive = 3.86
    near_field_m: Positive = 1.0


class Shadowing(_Frozen):
    """Correlated log-normal shadowing: exponential spatial correlation, seeded."""

    enabled: StrictBool = False
    variance_db2: NonNegative = 10.24
    decorrelation_m: Positive = 3.09
    seed: Seed = 1


class Fading(_Frozen):
    """Multipath (Rician) fading with spatial decorrelation, seeded."""

    enabled: StrictBool = False
    rician_k: NonNegative = 14.56
    wavelength_m: Positive = 0.125
    seed: Seed = 2


_MAX_LEVEL_DB = 1000.0


class Channel(_Frozen):
    """The radio channel between the robots and the base station (Section III-A, III-B).

    ``enabled = false`` models a perfect link everywhere (no virtual obstacles, ``R' = R``).
    ``margin_db`` (>= 0) is a pessimistic constant subtracted from the deterministic SNR for the
    random terms (log-normal shadowing, fading) that the symbolic model leaves out; ``bits``
    (1-32) is the quantizer's bits per coordinate of the communication-noise receiver (eq 50).
    Every level (dB, dBm) lies in [-1000, 1000], so that ``10^(SNR/10)`` is a finite double.
    """

    enabled: StrictBool = True
    receiver: Literal["packet-dropping", "communication-noise"] = "packet-dropping"
    threshold_db: Finite = 17.0
    transmit_power_dbm: Finite = 0.0
    noise_floor_dbm: Finite = -100.0
    margin_db: NonNegative = 0.0
    bits: int = 8
    grid_resolution_m: Positive = 0.5
    path_loss: PathLoss = PathLoss()
    shadowing: Shadowing = Shadowing()
    fading: Fading = Fading()

    @model_validator(mode="after")
    def _check_levels(self):
        # every level enters the SNR as 10^(x/10): keep it a finite positive double even when
        # three of them add up (|SNR| <= 3000 dB, 10^300)
        levels = (("threshold_db", self.threshold_db),
                  ("transmit_power_dbm", self.transmit_power_dbm),
                  ("noise_floor_dbm", self.noise_floor_dbm),
                  ("margin_db", self.margin_db),
                  ("path_loss.K_db", self.path_loss.K_db))
        for name, v in levels:
            if not -_MAX_LEVEL_DB <= v <= _MAX_LEVEL_DB:
                raise _geometry_error(
                    f"channel.{name}",
                    f"must lie in [-{_MAX_LEVEL_DB:g}, {_MAX_LEVEL_DB:g}] dB (the SNR "
                    f"10^(SNR/10) must stay a finite positive number), got {_fmt(v)}")
        if isinstance(self.bits, bool) or not 1 <= self.bits <= 32:
            raise _geometry_error("channel.bits", f"must be an integer in 1-32, got {self.bits!r}")
        return self


class Simulation(_Frozen):
    """Reference simulation settings.

    ``law`` picks the control law (:mod:`canav_verify.simulate.control`): ``"paper"``
    (``u = -mu grad phi``), ``"scheduled"`` (footnote 3's gain, ``-mu grad phi / (1 - w)``) or
    ``"psi"`` (``-mu grad psi``, ``psi = ln J - ln(beta')/kappa``). ``log10_mu`` (default
    ``navigation``'s) and ``v_max`` (an optional speed cap, m/s: it rescales the speed only, so
    a static target's paths are unchanged) are the gain and cap of the ``"scheduled"`` and
    ``"psi"`` laws; the paper's law always runs with ``navigation``'s certified gain, uncapped.
    """

    t_final: Positive = 200.0
    dt: Positive = 0.05
    estimate: Literal["perfect", "fused"] = "perfect"
    seed: Annotated[int, Field(ge=0)] = 0
    law: Literal["paper", "scheduled", "psi"] = "paper"
    log10_mu: Finite | None = None
    v_max: Positive | None = None


class Workspace(_Frozen):
    """A validated deployment: the input of every canav-verify computation.

    Build with :meth:`from_dict` or :func:`load_workspace`, which raise
    :class:`~canav_verify.errors.WorkspaceError` naming the offending field.
    """

    name: Name = ""
    description: Text = ""
    workspace: Disc
    robots: list[Robot] = Field(min_length=1)
    obstacles: list[Obstacle] = []
    base_station: BaseStation
    target: Target
    sensing: Sensing = Sensing()
    objective: Objective = Objective()
    navigation: Navigation
    certification: Certification
    channel: Channel = Channel()
    simulation: Simulation = Simulation()

    # ------------------------------------------------------------------ validation (DESIGN 3.1)
    @model_validator(mode="after")
    def _check_geometry(self):
        R = self.workspace.radius
        c = self.workspace.center
        names = [r.name for r in self.robots]
        for i, n in enumerate(names):
            if n in names[:i]:
                raise _geometry_error(f"robots[{i}].name", f"duplicate robot name {n!r}")
        r_s = self.sensing.r_s
        if r_s >= R:
            raise _geometry_error(
                "sensing.r_s", f"must be < workspace.radius ({_fmt(R)}), got {_fmt(r_s)}"
            )
        for i, rob in enumerate(self.robots):
            if _dist(rob.start, c) + rob.radius > R:
                raise _geometry_error(
                    f"robots[{i}].start",
                    f"robot {rob.name!r} at {list(rob.start)} with radius {_fmt(rob.radius)} "
                    "is not inside the workspace disc",
                )
        for k, ob in enumerate(self.obstacles):
            if _dist(ob.center, c) + ob.radius >= R:
                raise _geometry_error(
                    f"obstacles[{k}].center",
                    f"obstacle at {list(ob.center)} with radius {_fmt(ob.radius)} "
                    "is not strictly inside the workspace disc",
                )
        for (a, oa), (b, ob) in itertools.combinations(enumerate(self.obstacles), 2):
            if _dist(oa.center, ob.center) <= oa.radius + ob.radius:
                raise _geometry_error(
                    f"obstacles[{b}]", f"overlaps obstacles[{a}] (obstacles must be disjoint)"
                )
        for (_, ra), (b, rb) in itertools.combinations(enumerate(self.robots), 2):
            if _dist(ra.start, rb.start) <= ra.radius + rb.radius:
                raise _geometry_error(
                    f"robots[{b}].start", f"robot {rb.name!r} starts in collision with {ra.name!r}"
                )
        for i, rob in enumerate(self.robots):
            for k, ob in enumerate(self.obstacles):
                if _dist(rob.start, ob.center) <= rob.radius + ob.radius:
                    raise _geometry_error(
                        f"robots[{i}].start",
                        f"robot {rob.name!r} starts in collision with obstacles[{k}]",
                    )
        if _dist(self.base_station.position, c) > R:
            raise _geometry_error(
                "base_station.position",
                f"{list(self.base_station.position)} is outside the workspace disc",
            )
        reg = self.target.region
        if _dist(reg.center, c) + reg.radius > R:
            raise _geometry_error(
                "target.region", "the target region must lie inside the workspace disc"
            )
        for k, ob in enumerate(self.obstacles):
            if _dist(reg.center, ob.center) <= reg.radius + ob.radius:
                raise _geometry_error(
                    "target.region",
                    f"intersects obstacles[{k}]: the point target must stay out of obstacles",
                )
        if _dist(self.target.start, reg.center) > reg.radius:
            raise _geometry_error(
                "target.start", f"{list(self.target.start)} is outside target.region"
            )
        self._check_pair_distances()
        return self

    def _check_pair_distances(self):
        names = [r.name for r in self.robots]
        d = self.objective.d
        if isinstance(d, list):
            seen = set()
            for k, entry in enumerate(d):
                a, b = entry.robots
                for nm in (a, b):
                    if nm not in names:
                        raise _geometry_error(
                            f"objective.d[{k}].robots", f"unknown robot name {nm!r}"
                        )
                key = frozenset((a, b))
                if a == b or key in seen:
                    raise _geometry_error(
                        f"objective.d[{k}].robots", f"pair {[a, b]} is repeated or degenerate"
                    )
                seen.add(key)
            for a, b in itertools.combinations(names, 2):
                if frozenset((a, b)) not in seen:
                    raise _geometry_error("objective.d", f"missing the pair {[a, b]}")
        r_s = self.sensing.r_s
        for (i, j), dij in self.pair_distances().items():
            lo = self.robots[i].radius + self.robots[j].radius
            if not lo < dij < 2 * r_s:
                fld = "objective.d" if not isinstance(d, list) else "objective.d[...]"
                raise _geometry_error(
                    fld,
                    f"d for robots {names[i]!r}-{names[j]!r} must lie in (r_i + r_j, 2 r_s) = "
                    f"({_fmt(lo)}, {_fmt(2 * r_s)}), got {_fmt(dij)}",
                )

    # ------------------------------------------------------------------ derived views
    @property
    def n_robots(self) -> int:
        """N, the number of robots."""
        return len(self.robots)

    @property
    def n_obstacles(self) -> int:
        """M, the number of real obstacles."""
        return len(self.obstacles)

    def pair_distances(self) -> dict[tuple[int, int], float]:
        """``d_ij`` for every robot pair ``i < j`` (0-based indices), eq 15."""
        d = self.objective.d
        out = {}
        names = [r.name for r in self.robots]
        for i, j in itertools.combinations(range(len(names)), 2):
            if isinstance(d, list):
                for entry in d:
                    if set(entry.robots) == {names[i], names[j]}:
                        out[(i, j)] = entry.value
            else:
                out[(i, j)] = float(d)
        return out

    def to_centred(self, points) -> np.ndarray:
        """Translate points of the file's frame to the paper's frame (workspace centre at 0)."""
        return np.asarray(points, dtype=float) - np.asarray(self.workspace.center, dtype=float)

    def from_centred(self, points) -> np.ndarray:
        """Translate points of the paper's frame back to the file's frame."""
        return np.asarray(points, dtype=float) + np.asarray(self.workspace.center, dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """The workspace as plain data (JSON/TOML types); ``from_dict`` round-trips it exactly."""
        return self.model_dump(mode="json", exclude_none=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Workspace:
        """Validate plain data into a :class:`Workspace`.

        Raises
        ------
        WorkspaceError
            The first problem found, with the dotted name of the field.
        """
        if not isinstance(data, dict):
            raise WorkspaceError("", f"a workspace must be a table/object, got {type(data).__name__}")
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            raise _to_workspace_error(exc) from None


def _loc_to_field(loc) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in ("function-after", "list[PairDistance]", "float", "constrained-float"):
            continue
        elif "[" in str(part) and not str(part).startswith("["):
            continue  # pydantic's union-branch tags such as 'list[PairDistance]'
        else:
            out += ("." if out else "") + str(part)
    return out


def _short(text: str, n: int = 60) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def _to_workspace_error(exc: ValidationError) -> WorkspaceError:
    errors = exc.errors(include_url=False)
    # For unions (d = float | table) pydantic reports one error per branch: prefer the first.
    err = errors[0]
    if err["type"] == "canav_geometry":
        return WorkspaceError(err["ctx"]["field"], err["ctx"]["message"])
    field = _loc_to_field(err["loc"])
    value = err.get("input")
    kind = err["type"]
    ctx = err.get("ctx") or {}
    shown = _fmt(value) if isinstance(value, float) else _short(repr(value), 80)
    if kind == "extra_forbidden":
        return WorkspaceError(field, "unknown key")
    if kind == "missing" and err["loc"] and isinstance(err["loc"][-1], int):
        parent = _loc_to_field(err["loc"][:-1])
        return WorkspaceError(parent, f"has the wrong shape: too few items, got {shown}")
    if kind == "missing":
        return WorkspaceError(field, "missing required key")
    if kind == "greater_than":
        return WorkspaceError(field, f"must be > {_fmt(ctx.get('gt'))}, got {shown}")
    if kind == "greater_than_equal":
        return WorkspaceError(field, f"must be >= {_fmt(ctx.get('ge'))}, got {shown}")
    if kind == "finite_number":
        return WorkspaceError(field, f"must be a finite number, got {shown}")
    if kind in ("float_type", "float_parsing"):
        return WorkspaceError(field, f"must be a number, got {shown}")
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return WorkspaceError(field, f"must be an integer, got {shown}")
    if kind == "bool_type":
        return WorkspaceError(field, f"must be true or false, got {shown}")
    if kind == "string_type":
        return WorkspaceError(field, f"must be a string, got {shown}")
    if kind == "string_too_long":
        return WorkspaceError(field, f"must have at most {ctx.get('max_length')} characters, "
                                     f"got {len(value)}")
    if kind in ("tuple_type", "too_short", "too_long", "list_type"):
        return WorkspaceError(field, f"has the wrong shape: {err['msg'].lower()}, got {shown}")
    if kind == "literal_error":
        return WorkspaceError(field, f"must be one of {ctx.get('expected')}, got {shown}")
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    return WorkspaceError(field, msg)


def loads_workspace(text: str, fmt: Literal["toml", "json"] = "toml") -> Workspace:
    """Parse and validate a workspace from a TOML or JSON string.

    Parameters
    ----------
    text : str
        The file's content.
    fmt : {"toml", "json"}
        Its format.
    """
    return _from_text(text, fmt, "workspace")


def _from_text(text: str, fmt: str, what: str) -> Workspace:
    if fmt not in ("toml", "json"):
        raise WorkspaceError("fmt", f"must be 'toml' or 'json', got {fmt!r}")
    try:
        data = parse_toml(text, what) if fmt == "toml" else parse_json(text, what)
    except InputError as exc:  # nesting, size, a non-finite number: by field, else by file
        raise (WorkspaceError(exc.field, exc.message) if exc.field
               else WorkspaceError("", str(exc))) from None
    return Workspace.from_dict(data)


def load_workspace(path) -> Workspace:
    """Load and validate a workspace file (``.toml`` or ``.json``) through the input boundary
    (:mod:`canav_verify._input`: UTF-8 with or without BOM, 16 MB, depth 64, strings of at most
    10,000 characters).

    Raises
    ------
    WorkspaceError
        The file cannot be read, decoded or parsed, or a field is invalid (the message names it).
    """
    p = Path(path)
    try:
        text = read_text(p, "workspace")
    except InputError as exc:
        raise WorkspaceError("", str(exc)) from None
    fmt = "json" if p.suffix.lower() == ".json" else "toml"
    return _from_text(text, fmt, f"workspace {str(p)!r}")


def workspace_json_schema() -> dict[str, Any]:
    """The JSON Schema of the workspace file format, exported from the models."""
    schema = Workspace.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = "canav-workspace/1"
    return schema
