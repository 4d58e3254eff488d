"""Krawczyk's test and a positive-definiteness test on interval matrices, in any arithmetic.

Both take interval values that support ``+ - *`` with floats and with each other, a constructor
``make(lo, hi)`` of intervals with float ends, and ``lo(v)``/``hi(v)`` giving comparable ends.
They are written once and run by the prover (float intervals) and by the re-check (arb
intervals); every float they are given (``y``, ``Y``, ``P``) is a free choice that cannot make a
false claim pass.

* :func:`krawczyk_contains`: with ``F`` continuously differentiable on the box ``Q``,
  ``K = y - Y F(y) + (I - Y F'(Q)) (Q - y)``; ``K`` inside the interior of ``Q`` proves that
  ``F`` has exactly one zero in ``Q`` (Krawczyk 1969, Moore 1977).
* :func:`congruent_gershgorin`: ``P C P^T`` strictly diagonally dominant with a positive
  diagonal for every symmetric matrix in the interval matrix ``C`` (``P`` invertible float)
  proves ``C`` positive definite on the box (Sylvester's law of inertia and Gershgorin's
  theorem).
"""

from __future__ import annotations

__all__ = ["congruent_gershgorin", "krawczyk_contains"]


def krawczyk_contains(Fy, jac, Y, y, qlo, qhi, make, lo, hi) -> bool:
    """Whether Krawczyk's operator maps the box ``[qlo, qhi]`` into its interior.

    Parameters
    ----------
    Fy : list of intervals
        ``F`` enclosed at the point ``y``.
    jac : list of lists of intervals
        ``jac[a][b]`` encloses ``dF_a / dq_b`` over the box.
    Y : sequence of sequences of float
        An approximate inverse of ``F'(y)``.
    y, qlo, qhi : sequences of float
        ``y`` inside the box.
    make, lo, hi : callables
    """
    n = len(y)
    if not all(qlo[a] <= y[a] <= qhi[a] for a in range(n)):
        return False
    dq = [make(qlo[c], qhi[c]) - make(y[c], y[c]) for c in range(n)]
    for a in range(n):
        s = make(y[a], y[a])
        for b in range(n):
            s = s - Fy[b] * float(Y[a][b])
        for c in range(n):
            m = make(1.0, 1.0) if a == c else make(0.0, 0.0)
            for b in range(n):
                m = m - jac[b][c] * float(Y[a][b])
            s = s + m * dq[c]
        if not (lo(s) > qlo[a] and hi(s) < qhi[a]):
            return False
    return True


def congruent_gershgorin(C, P, make, lo) -> bool:
    """Whether ``P C P^T`` is diagonally dominant with a positive diagonal (C is PD).

    Parameters
    ----------
    C : list of lists of intervals
        Symmetric interval matrix (``C[a][b]`` and ``C[b][a]`` the same enclosure).
    P : sequence of sequences of float
        Invertible (e.g. the inverse of a Cholesky factor of C's midpoint).
    """
    n = len(C)
    M = [[make(0.0, 0.0) for _ in range(n)] for _ in range(n)]
    for a in range(n):
        for b in range(n):
            s = make(0.0, 0.0)
            for c in range(n):
                for d in range(n):
                    if float(P[a][c]) != 0.0 and float(P[b][d]) != 0.0:
                        s = s + C[c][d] * make(float(P[a][c]), float(P[a][c])) * float(P[b][d])
            M[a][b] = s
    for a in range(n):
        d = M[a][a]
        for b in range(n):
            if b != a:
                d = d - abs(M[a][b])
        if not lo(d) > 0:
            return False
    return True
