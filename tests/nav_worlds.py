"""Small workspace files for the navigation tests, written by one builder (not a test module).

Every world has a base station at the origin, sensing ``alpha = 0.01, r_s = 3``, ``nu = 10``,
``mu = 1``, ``epsilon = 2`` and no radio channel; the caller chooses the robots, obstacles,
target disc, workspace radius, ``d``, ``kappa`` and ``delta``.
"""

from __future__ import annotations

import copy

from canav_verify.navigation.record import NavigationTree

__all__ = ["tampered", "world_toml"]


def world_toml(*, name: str, robots, obstacles=(), target=(2.0, 0.0), target_radius=0.5,
               radius=10.0, d=4.0, kappa=4.0, delta=0.5, description: str = "") -> str:
    """The TOML text of a small world.

    Parameters
    ----------
    name : str
    robots : sequence of (x, y)
        Start positions; the robots are named r1, r2, ... with radius 1.
    obstacles : sequence of ((x, y), radius)
    target : (x, y)
        The target's start and the centre of its region (a disc of ``target_radius``).
    radius, d, kappa, delta : float
        Workspace radius, the objective's ``d``, ``navigation.kappa``, ``certification.delta``.
    """
    parts = [f'name = "{name}"', f'description = "{description or name}"',
             f"[workspace]\ncenter = [0.0, 0.0]\nradius = {radius}"]
    parts += [f'[[robots]]\nname = "r{k + 1}"\nradius = 1.0\nstart = [{x}, {y}]'
              for k, (x, y) in enumerate(robots)]
    parts += [f'[[obstacles]]\nname = "o{k}"\ncenter = [{c[0]}, {c[1]}]\nradius = {r}'
              for k, (c, r) in enumerate(obstacles)]
    tx, ty = target
    parts += ["[base_station]\nposition = [0.0, 0.0]",
              f"[target]\nstart = [{tx}, {ty}]\n"
              f"region = {{ center = [{tx}, {ty}], radius = {target_radius} }}",
              "[sensing]\nalpha = 0.01\nr_s = 3.0",
              f"[objective]\nnu = 10.0\nd = {d}",
              f"[navigation]\nkappa = {kappa}\nmu = 1.0",
              f"[certification]\ndelta = {delta}\nepsilon = 2.0",
              "[channel]\nenabled = false"]
    return "\n".join(parts) + "\n"


def tampered(record: dict, **changes) -> dict:
    """A copy of a navigation record whose tree has some fields replaced (tamper tests)."""
    rec = copy.deepcopy(record)
    tree = NavigationTree.from_dict(rec["tree"])
    fields = {k: getattr(tree, k) for k in ("dim", "root_lo", "root_hi", "split_parent",
                                            "split_dim", "claims", "constraint", "vectors",
                                            "masks", "radial")}
    fields.update(changes)
    rec["tree"] = NavigationTree(**fields).to_dict()
    return rec
