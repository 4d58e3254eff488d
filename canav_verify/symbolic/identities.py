"""Checks of the paper's printed identities: each decided symbolically or at 50 digits.

``check_identities()`` returns one :class:`IdentityCheck` per (equation, method). A check is
*symbolic* when ``sympy.simplify(lhs - rhs) == 0`` decides it: the chain-rule identities
(eqs 28, 29, 30, 38, 40, 47) are decided for abstract ``J`` and ``beta'`` (any C2 functions, so for
every model at once), eqs 15, 31, 34 on ``ModelSpec.symbolic``. The others are decided with
mpmath at 50 significant digits at seeded points that satisfy the identity's hypotheses (a global
minimum of J, a boundary point, a constructed critical point of phi, ...; see ``_points``), the
two sides computed independently: the left side by ``sympy.diff`` of the definitions, the right
side as printed. A printed identity that is wrong is a finding: verdict ``"fails"`` with the
counterexample, never an edited statement (the note says what does hold).
"""

from __future__ import annotations

from functools import lru_cache

import mpmath as mp
import numpy as np

from canav_verify.errors import ArgumentError
from canav_verify.symbolic import _checks_numeric, _checks_symbolic
from canav_verify.symbolic._identity_verdicts import DIGITS, Counterexample, IdentityCheck

__all__ = ["Counterexample", "IdentityCheck", "check_identities"]

def check_identities(*, seed: int = 0, n_points: int = 3) -> tuple[IdentityCheck, ...]:
    """Check eqs 15, 18, 20, 28, 29, 30, 31, 34, 38, 39, 40, 41-42, 43 and 47 of the paper.

    Parameters
    ----------
    seed : int, keyword-only
        Seed of the numeric points (the result is a deterministic function of it).
    n_points : int, keyword-only
        Seeded points per numeric check (>= 1).

    Returns
    -------
    tuple of IdentityCheck
        Sorted by equation number; chain-rule identities appear twice (symbolic for abstract
        ``J, beta'``, and numeric on the model of N = 2 robots, M' = 1 obstacle).
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ArgumentError(f"seed: must be an integer >= 0, got {seed!r}")
    if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) or n_points < 1:
        raise ArgumentError(f"n_points: must be an integer >= 1, got {n_points!r}")
    return _checks(int(seed), int(n_points))


@lru_cache(maxsize=4)
def _checks(seed: int, n_points: int) -> tuple:
    """The checks for one seed (deterministic and immutable, so computed once per process)."""
    out = list(_checks_symbolic.all_checks())
    with mp.workdps(DIGITS + 20):
        out += _checks_numeric.all_checks(seed=seed, n_points=n_points)

    def key(c):
        num = int("".join(ch for ch in c.equation.split()[1].split("-")[0] if ch.isdigit()))
        return (num, c.method != "symbolic")

    return tuple(sorted(out, key=key))
