"""Small workspace files for the navigation tests, written by one builder (not a test module).

Every world has a base station at the origin, sensing ``alpha = 0.01, r_s = 3``, ``nu = 10``,
``mu = 1``, ``epsilon = 2`` and no radio channel; the caller chooses the robots, obstacles,
target disc, workspace radius, ``d``, ``kappa`` and ``delta``.
"""

from __future__ import annotations

import copy

import numpy as np

from canav_verify.checker import navigation_fast
from canav_verify.checker.navigation_replay import _Checker, recheck_navigation
from canav_verify.navigation.nf_region import navigation_region
from canav_verify.navigation.record import UNDECIDED, NavigationTree, split_point

__all__ = ["assert_leaves_recheck", "record_around", "tampered", "world_toml"]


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


def record_around(ev, point, width, code, weights, *, kappa, delta):
    """An inconclusive navigation record whose only closed leaf is a box of side <= width
    holding ``point``, with claim ``code`` and the vector ``weights`` (then zeros), mask 0.

    Returns
    -------
    (dict, ndarray, ndarray)
        The record and the leaf box's corners.
    """
    rlo, rhi = (np.array(v) for v in ev.region.root)
    lo, hi = rlo.copy(), rhi.copy()
    parents, dims, claims = [], [], []
    box_id = 0
    while (hi - lo).max() > width:
        j = int(np.argmax(hi - lo))
        k = len(parents)
        parents.append(box_id)
        dims.append(j)
        mid = float(split_point(lo[j], hi[j]))
        if point[j] < mid:
            hi[j], box_id, other = mid, 2 * k + 1, 2 * k + 2
        else:
            lo[j], box_id, other = mid, 2 * k + 2, 2 * k + 1
        claims.append((other, UNDECIDED))
    claims.append((box_id, code))
    claims.sort()
    vec = np.zeros((1, ev.psi.dim))
    vec[0, :len(weights)] = weights
    tree = NavigationTree(dim=ev.region.dim, root_lo=rlo, root_hi=rhi, split_parent=parents,
                          split_dim=dims, claims=[c for _, c in claims], constraint=[],
                          vectors=vec, masks=[0], radial=[])
    reg = ev.region
    record = {"format": "canav-navigation-record/1", "kappa": float(kappa).hex(),
              "delta": float(delta).hex(),
              "disc": {"center": [float(v).hex() for v in reg.disc_center],
                       "radius": float(reg.disc_radius).hex()},
              "n_robots": reg.n_robots, "pair_keys": [list(k) for k in reg.model.pair_keys],
              "verdict": "inconclusive", "tree": tree.to_dict(), "witness": None}
    return record, lo, hi


def assert_leaves_recheck(record, prepared, code, *, kappa, delta):
    """The record re-checks in arb and by default, and the directed-rounding fast pass alone
    proves every leaf with claim ``code``."""
    assert recheck_navigation(record, prepared, arith="arb") == []
    assert recheck_navigation(record, prepared) == []
    tree = NavigationTree.from_dict(record["tree"])
    lo, hi, _ = tree.boxes()
    ch = _Checker(navigation_region(prepared, delta=delta))
    fast = navigation_fast.prove_leaves(ch, tree, lo, hi, kappa)
    assert fast[tree.claims == code].all()
