"""The certificate's ``conditions.navigation`` entry (the lead wires it into certify)."""

from __future__ import annotations

from canav_verify.errors import ArgumentError

__all__ = ["STATEMENT", "navigation_conditions"]

STATEMENT = (
    "NF(kappa, delta): for every target position x in the target region, every critical point "
    "of phi(., x) in the interior of F' (real and virtual obstacles, R') with J >= delta is a "
    "strict saddle: hess psi, and hess phi, has a negative eigenvalue there (phi^kappa = "
    "sigmoid(kappa psi), psi = log J - log(beta')/kappa). Consequence for a static target: the "
    "gradient flow qdot = -mu grad phi (any mu > 0) keeps the robots in F' (Lemma 3); every "
    "trajectory's limit set consists of critical points (LaSalle), and the starts whose limit "
    "is a strict saddle form a set of measure zero (stable-manifold theorem; Lee, Simchowitz, "
    "Jordan and Recht 2016), so from almost every start the robots converge to critical points "
    "with J < delta, as for the navigation functions of Koditschek and Rimon (1990). J's cone "
    "points q_j = x (where J is not differentiable) are no critical points: the radial claims "
    "show that the field does not vanish near them. A moving target needs the moving-target "
    "condition in addition.")


def navigation_conditions(result, region=None, *, kappa_bracket=None, paper_T=None) -> dict:
    """Build ``conditions.navigation`` from a :class:`NavigationResult`.

    Parameters
    ----------
    result : NavigationResult
    region : dict, optional
        The region as JSON (``NavigationRegion.describe()``).
    kappa_bracket : KappaBracket, optional
        From :func:`~canav_verify.navigation.kappa.find_kappa`.
    paper_T : dict, optional
        The paper's thresholds, e.g. ``{"T_eq32": 777.0, "T_eq33": ...}`` (sound upper values);
        each gets the ratio ``T / kappa_certified`` next to the bracket.

    Returns
    -------
    dict
    """
    if not hasattr(result, "verdict") or not hasattr(result, "record"):
        raise ArgumentError(f"result: must be a NavigationResult, got {type(result).__name__}")
    out = {
        "verdict": result.verdict,
        "status": result.status,
        "kappa": result.kappa,
        "delta": result.delta,
        "region": region,
        "leaf_counts": dict(result.counts),
        "boxes": result.boxes,
        "seconds": result.seconds,
        "failure_witness": result.witness,
        "undecided_volume": result.undecided_volume,
        "undecided_fraction": (result.undecided_volume / result.region_volume
                               if result.region_volume > 0 else 0.0),
        "undecided_boxes": list(result.undecided_boxes[:5]),
        "critical_points": list(result.critical_points[:20]),
        "statement": STATEMENT,
        "message": result.message,
        "proof": result.record,
    }
    if kappa_bracket is not None:
        kb = kappa_bracket.to_dict()
        if paper_T and kappa_bracket.upper is not None:
            kb["paper_T"] = {k: {"T": v, "ratio_to_certified_kappa": v / kappa_bracket.upper}
                             for k, v in paper_T.items()}
        out["kappa_bracket"] = kb
    return out

