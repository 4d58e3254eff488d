"""Sound bounds: regions, witness search, interval branch and bound, proof trees and replay.

* :class:`Region` (``region``): a root box and a SymPy Boolean constraint; the paper's regions
  are built in :mod:`canav_verify.certificates.paper_regions`.
* :func:`bound_sup` / :func:`bound_inf` (``engine``): a :class:`Bracket` whose sound side comes
  from outward-rounded interval branch and bound and whose witness side from a certainly
  feasible point; :func:`prove_empty`. With ``centered=True``
  the enclosures add mean-value forms and a Lagrangian relaxation (``centered``).
* :func:`relative_to_target` / :func:`reduce_rotation` (``frames``): the target-relative frame
  and the proved rotation reduction (a relaxation whose sound side is the original's).
* :func:`search_witness` (``witness``): seeded multi-start local optimisation, never a bound.
* :class:`ProofTree` (``proof``): the bisection record of a bound, compact JSON.
* :func:`replay` (``replay``): re-proves a tree's leaves in arb arithmetic.
"""

from canav_verify.bounds.bracket import Bracket
from canav_verify.bounds.engine import EmptinessResult, bound_inf, bound_sup, prove_empty
from canav_verify.bounds.frames import is_rotation_invariant, reduce_rotation, relative_to_target
from canav_verify.bounds.proof import ProofTree, TreeStructureError
from canav_verify.bounds.region import Region
from canav_verify.bounds.replay import ReplayResult, replay
from canav_verify.bounds.witness import WitnessResult, search_witness

__all__ = [
    "Bracket",
    "EmptinessResult",
    "ProofTree",
    "Region",
    "ReplayResult",
    "TreeStructureError",
    "WitnessResult",
    "bound_inf",
    "bound_sup",
    "is_rotation_invariant",
    "prove_empty",
    "reduce_rotation",
    "relative_to_target",
    "replay",
    "search_witness",
]
