"""The lemmas' quantities for the engine: each condition's quantities with their regions built.

Canonical names (DESIGN 3.4): ``inf_h_printed``, ``inf_h_active``, ``sup_A_norm2``, ``sup_J``,
``inf_grad_J``, ``sup_grad_beta_over_beta``, ``sup_ratio_eq32``, ``inf_beta_grad_J``,
``sup_beta``, ``sup_beta_grad_x_J_norm_x`` and ``inf_eps_ij:robot<i>-obstacle<o>``. Each is
defined in its condition's module (:mod:`canav_verify.certificates.conditions`); every
expression comes from the SymPy model and the regions are the paper's, exactly as printed
(:mod:`canav_verify.certificates.paper_regions`), with ``x`` over the target-region disc.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from canav_verify.certificates import conditions
from canav_verify.certificates.conditions import lemma1, lemma4, lemma5
from canav_verify.certificates.conditions._base import Quantity
from canav_verify.certificates.conditions.lemma5 import eps_s_of
from canav_verify.certificates.paper_regions import region_of

__all__ = ["ENGINE_BOXES", "ENGINE_OPTIONS", "QuantitySpec", "e_region", "eps_s_of", "f3_region",
           "lemma1_region", "lemma5_quantities", "paper_quantities"]

ENGINE_OPTIONS = {
    # measured (issues 16, 21; 200,000 boxes, gap 1e-3), relative gaps without -> with HC4
    # contraction; the checker re-proves the records in batches (checker.directed_hc4) and
    # centred leaves by the mean-value form in directed rounding, each in about a second.
    # paper-fig3 1.9e-2 -> 7.8e-4 (49k boxes); paper-fig2 8.2e-4 -> 4.2e-4 (115 boxes)
    # + pattern (engine6: raised cut, compass witness with boundary restoration and pattern moves,
    # no SLSQP polish): paper-fig3 19,255 -> 2,241 boxes, both converged
    "sup_A_norm2": ("contracted+pattern",),
    # paper-fig2 9.5e-5 (200k boxes) -> 3.5e-4 in 323 boxes; paper-fig3 4.9e-1 (20k boxes) ->
    # 9.1e-4 converged in 40k boxes (30,255 records, replay 0.9 s)
    # + pattern: paper-fig3 6.0e-3 (box budget, 20k) -> 5.0e-4 converged in 18,653 boxes;
    # paper-fig2 111 -> 75 boxes; ref-three-robots (box budget either way) witness 5264 -> 5213
    # + a centred contracted run: on the two-robot worlds the sup sits where both
    # robots touch the wall and each other; the pattern witness misses it (ref-two-robots-
    # certified 132.8 against 141.1) and the relaxation needs the centred forms. At 4x boxes:
    # ref-two-robots-certified 0.135 -> 9.4e-4, ref-two-robots-one-obstacle 2.0e-2 -> 4.9e-4,
    # paper-fig5 converged (5.0e-4); paper-fig3 unchanged (pattern converges first, 2.9 s)
    "sup_J": ("contracted+pattern", "centered+contracted"),
    # paper-fig2 1.8e-3 -> 8.8e-4 (30k boxes; the checker's replay 2.2 s)
    "sup_ratio_eq32": ("contracted",),
    # paper-fig2 1.4e-3 -> 7.9e-4 (25k boxes; replay 6.6 s)
    # + cut (the raised cut alone; pattern gave more records): paper-fig2 17,807 -> 9,023 boxes
    "inf_beta_grad_J": ("contracted+cut",),
    # beta' depends on q only: the smear split never cuts x. paper-fig2 centred 9.9e-4 in 31k
    # boxes -> 5.1e-4 in 613; paper-fig3 centred 0.49, contracted 0.38, centred+contracted 0.24
    # (absolute split) -> 3.9e-2 (smear, replay 4.3 s)
    # + log (bound g = sum log Max(beta'_k, eps), bounds.transform): paper-fig3 0.49 at 20k boxes
    # -> 9.3e-4 converged in ~170k boxes (2.9 s), no contraction records
    # + a rotation-reduced run where the first stops short (issue 16; no obstacle: the
    # maximisers form a circle about the workspace centre; bounds.frames.reduce_rotation, the
    # checker's own reduction in checker.rotation): ref-two-robots-certified 1.4e-2 -> 5.6e-4
    # (the reduced run converges in 4,195 boxes, 1.0 s; the witness stays the first run's)
    "sup_beta": ("centered+smear+log", "centered+smear+log+rotation"),
    # paper-fig2 8.9e-3 (200k boxes) -> 8.1e-4 in 3.5k; paper-fig3 7.7e-2 -> 8.1e-3 (contracted
    # with the absolute split: 4.8e-2; replay 5.3 s)
    # + vertex (corner7: the max of ||sum_k u_k grad beta'_k|| over a box is at a vertex,
    # bounds.vertex; the checker's own vertex test re-proves the leaves): paper-fig3 20k boxes
    # 7.8e-2 -> 2.9e-2 (+3 s), 200k 8.1e-3 -> 4.4e-3 (66 s wall loaded, 199k records, +26 MB
    # certificate: not taken); ref-three-robots 20k 0.42 -> 0.26 (3.9 -> 17.5 s: 64 vertices)
    # + the wall's disc cut off the vertices (round 8, bounds.disc_clip: every worst leaf
    # straddled both robots' walls, its corners up to 2 m outside): paper-fig3 20k 2.7e-2 ->
    # converged 3.0e-4 in 19,907 boxes (6.9 s); ref-two-robots-certified 2.5e-2 -> 6.4e-4,
    # ref-two-robots-one-obstacle 2.3e-2 -> 1.7e-4; paper-fig5 2.1e-2 -> 1.3e-2 (with the corner
    # seeds' witness 25.548; robots at the corners of the wall and a small obstacle; 40k boxes:
    # 2.7e-4)
    # + seeded (the polished seeds are the engine's first incumbent; its own witness trailed,
    # paper-fig3 28.650 against 28.695, and pruned less): at 20k boxes paper-fig3 converges in
    # 10,721 boxes (9.2e-4), paper-fig5 in 4,289 (9.7e-4)
    "sup_grad_beta_over_beta": ("centered+contracted+smear+vertex+seeded",),
    # paper-fig2 1.7e-2 -> 8.3e-4 centred (105k boxes; centred+contracted 9.0e-4 in 23k, but
    # its better witness of R0 is a worse one of the paper law's R: ref-two-robots-one-obstacle's
    # moving-target "fails" became "inconclusive")
    "sup_moving_target_R0": ("centered",),
    # issue 16: one robot's exact form Min(||Phi x||, V0) (exact_forms); the smear split
    # then cuts x, where ||Phi x|| varies: paper-fig2 0.31 (200k boxes) -> 9.7e-4 in 58k,
    # ref-one-robot-certified-moving 0.22 -> 7.0e-4 in 142k (the absolute split: 1.03e-3 at 200k)
    "sup_moving_target_V0": ("centered+smear",),
    # issue 16: one robot's proved form of -Gamma/|Xi| (conditions.lemma5), at 200k
    # boxes: obstacle 0 original 0.43 -> form 0.12 -> centred 1.2e-3 (the original run keeps
    # the better witness); a team's eps_ij have no form, its centred run is refused and the
    # natural enclosure is kept
    "inf_eps_ij": ("original", "centered"),
    # paper-fig2 (original, centered) 2.3e-3 in 2 x 200k boxes -> 9.9e-4 in 6.4k; paper-fig3
    # 0.53 -> 0.37 (smear: 0.91, the objective depends on every dimension)
    # + taylor (issues 16, 21; bounds.taylor: second-order bound of log f and the monotonicity
    # test; one robot's form has an Abs, so it stays centred+contracted): paper-fig3 0.71 (20k
    # boxes, 1.3 s CPU) / 0.37 (200k) -> 8.8e-4 converged in 156k boxes (8.3 s CPU, replay 4.1 s);
    # paper-fig5 0.85 -> 5.5e-4 in 84k (8.0 s); at 200k boxes ref-two-robots-certified 0.29 ->
    # 8.0e-2 (its sup is where a robot sits on the target, grad_x J's singular set) and
    # ref-two-robots-one-obstacle 0.61 -> 0.32 (its x-gradient at the sup is 2.5x paper-fig3's:
    # the Taylor bound is first order in x on the target disc's edge)
    "sup_beta_grad_x_J_norm_x": ("centered+contracted+taylor",),
}
"""Per quantity, the engine runs ``certify`` makes, in order (default: ``("original",)``):
``"original"`` is the natural interval enclosure, ``"centered"`` adds the mean-value forms and the
Lagrangian relaxation (``SearchOptions(centered=True)``, replayed by the checker), ``"smear"``
(with ``"centered"``) splits each box where the gradient enclosure says the objective varies
most, never along a dimension it does not depend on, and ``"+contracted"`` narrows every new
box by HC4 on the region's constraints and the objective cut (``contract=True``; the tree
records each contraction, which the checker re-proves); with ``"+contracted"``, ``"+cut"``
raises the objective cut (``certify.CUT_GAP``) and ``"+pattern"`` also swaps the SLSQP polish
for the compass witness search with boundary restoration and pattern moves; ``"+log"`` bounds
``g = log f``, the sum of the logs of the product's factors, with the gap target absolute on
``g``, and records the transform (:mod:`canav_verify.bounds.transform`); ``"+rotation"`` (a
sup) bounds the sound side over the region relaxed to its rotation-invariant conjuncts with the
rotation about the workspace centre fixed (:func:`canav_verify.bounds.frames.reduce_rotation`;
left out when the objective is not proved invariant), keeps no witness of it and records the
reduction; ``"+seeded"`` starts the engine from the polished structured seeds
(:mod:`canav_verify.bounds.seeds`; ``SearchOptions.starts``); ``"+vertex"``
also bounds a sup of a norm of affine vectors times factors at the box's vertices
(:mod:`canav_verify.bounds.vertex`); ``"+taylor"`` also bounds a sup of a product of clamps and
norms by the second-order Taylor form of its log and drops the boxes the monotonicity test
proves hold no maximiser (:mod:`canav_verify.bounds.taylor`, at most
``certify.TAYLOR_MAX_DIM`` dimensions, at least ``certify.TAYLOR_MIN_BOXES`` boxes). A
contracted run
with more than
``certify.MAX_CONTRACTIONS`` records is replaced by the same run without contraction. A run that
converges ends the list; of several runs the tighter sound side and the better witness side
are kept."""

ENGINE_BOXES: dict = {
    # the log form converges at ~170k boxes on paper-fig3 (a 20k-box budget gives 0.86 in g)
    "sup_beta": 10,
    # the centred contracted run converges at 58-77k boxes on the two-robot worlds
    "sup_J": 4,
}
"""Per quantity, a factor on the box budget ``max_boxes`` of each of its runs (default 1):
deterministic, sized where a quantity measured close to its gap target."""


@dataclass(frozen=True)
class QuantitySpec(Quantity):
    """One bounded quantity with its region built: a condition's
    :class:`~canav_verify.certificates.conditions._base.Quantity` whose ``region`` is the
    engine's :class:`~canav_verify.bounds.region.Region` (built from the ``RegionRef`` by
    :func:`~canav_verify.certificates.paper_regions.region_of`) instead of its name.

    ``expr`` may also be a tuple: the original expression followed by a proved exact form on the
    region (:mod:`canav_verify.certificates.exact_forms`); the witness side uses the first.
    """

    @classmethod
    def built(cls, quantity: Quantity, region) -> QuantitySpec:
        """``quantity`` over the built ``region`` (every other field kept)."""
        return cls(**{f.name: getattr(quantity, f.name) for f in fields(Quantity)}
                   | {"region": region})

    @property
    def runs(self) -> tuple:
        """The engine runs for this quantity (:data:`ENGINE_OPTIONS`, by its name or the part
        before ``:``, e.g. ``inf_eps_ij``)."""
        return ENGINE_OPTIONS.get(self.name, ENGINE_OPTIONS.get(self.name.partition(":")[0],
                                                                ("original",)))

    def max_boxes(self, budget: int) -> int:
        """The box budget of each of its runs (:data:`ENGINE_BOXES` times ``budget``)."""
        return int(round(budget * ENGINE_BOXES.get(self.name, 1)))

    def expression(self, grad_floor=None):
        """The SymPy expression (with the ``||grad J||`` floor where it applies)."""
        return self.expr(grad_floor) if callable(self.expr) else self.expr

    @property
    def uses_floor(self) -> bool:
        return callable(self.expr)


def _built(prepared, defs, *, delta, epsilon, goal=None) -> list[QuantitySpec]:
    """The quantities with their regions, one Region object per region name."""
    regions = {}
    eps_hi = eps_s_of(prepared)[1]
    out = []
    for q in defs:
        if q.region.name not in regions:
            regions[q.region.name] = region_of(prepared, q.region, delta=delta,
                                               epsilon=epsilon, eps_s_upper=eps_hi, goal=goal)
        out.append(QuantitySpec.built(q, regions[q.region.name]))
    return out


def paper_quantities(prepared, *, delta, epsilon, goal=None, of=None) -> list[QuantitySpec]:
    """Every condition's quantities for a prepared workspace (regions shared by name); ``goal``
    is the J-level of F_d (eq 51's goal level, issue 17; default ``delta``); ``of`` keeps the
    quantities of those condition modules only (default: every one)."""
    defs = conditions.quantities(prepared, delta=delta, epsilon=epsilon, of=of)
    return _built(prepared, defs, delta=delta, epsilon=epsilon, goal=goal)


def lemma1_region(prepared, delta):
    """E with D(q) non-empty (Lemma 1), over q only (h does not depend on x)."""
    return region_of(prepared, lemma1.E_D, delta=delta, epsilon=None)


def e_region(prepared):
    """E (Lemma 1: every q_j in the workspace disc) with x over the target region."""
    return region_of(prepared, lemma1.E, delta=None, epsilon=None)


def f3_region(prepared, delta, eps):
    """F3(delta, epsilon) of eq 26 (the reduced form), with x over the target region."""
    return region_of(prepared, lemma4.F3, delta=delta, epsilon=eps)


def lemma5_quantities(prepared, *, delta) -> list[QuantitySpec]:
    """Lemma 5's ``eps_ij`` (eq 42), bounded from below by ``inf -Gamma / |Xi|``
    (:func:`canav_verify.certificates.conditions.lemma5.quantities`)."""
    return _built(prepared, lemma5.quantities(prepared, delta=delta, epsilon=None),
                  delta=delta, epsilon=None)
