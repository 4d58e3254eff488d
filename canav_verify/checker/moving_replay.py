"""Re-proof in arb of the moving-target condition's critical point (issue 18, item 2).

The certificate's ``conditions.moving_target.unmeetable`` records a box ``Q`` (model frame), a
float target point ``x``, the Krawczyk centre ``y`` and matrix ``Y``. Re-proved here with the
navigation re-check's arb evaluators (:mod:`.navigation_replay`: arb balls, then exact-end-point
intervals), independently of the prover's float intervals:

* ``x`` lies in the workspace file's target disc (exact rationals);
* on ``Q``: every ``beta'_ij >= epsilon`` and ``J >= delta`` (so ``Q`` lies in F3, eq 26),
  ``(grad_x J)^T Phi x > 0`` (``Phi`` and the frame offset enclosed one ulp around their
  doubles, which contains the decimals the model uses) and ``(grad_x J)^T Phi x / J`` at least
  the recorded ``psi_dot_lower``;
* Krawczyk's operator maps ``Q`` into its interior: ``grad psi(., x)`` has a unique zero in ``Q``.
"""

from __future__ import annotations

import base64
import math
from fractions import Fraction

import numpy as np
from flint import arb

from canav_verify.checker.navigation_replay import _Ball, _Checker, _Ends
from canav_verify.errors import ArgumentError
from canav_verify.navigation import compose
from canav_verify.navigation.krawczyk import krawczyk_contains
from canav_verify.navigation.nf_region import navigation_region

__all__ = ["recheck_moving_witness"]


def _in_disc(prepared, x) -> bool:
    reg = prepared.workspace.target.region
    c = [Fraction(float(v)) for v in prepared.center]
    d = [Fraction(x[k]) + c[k] - Fraction(float(reg.center[k])) for k in range(2)]
    return d[0] ** 2 + d[1] ** 2 <= Fraction(float(reg.radius)) ** 2


def _around(A, v: float):
    return A.make(math.nextafter(v, -math.inf), math.nextafter(v, math.inf))


def _one(ch, A, w, prepared, kappa, delta, epsilon) -> str:
    L, n = ch.L, ch.q
    x = [float.fromhex(v) for v in w["x"]]
    qlo = [float.fromhex(v) for v in w["q_lo"]]
    qhi = [float.fromhex(v) for v in w["q_hi"]]
    y = [float.fromhex(v) for v in w["y"]]
    Y = np.frombuffer(base64.b64decode(str(w["Y"]).encode("ascii"), validate=True),
                      dtype="<f8").reshape(n, n)
    V = ch._values(A, qlo + x, qhi + x, 0, full=True)
    if not all(bool(A.lo(V[i]) >= epsilon) for i in L.beta):
        return "a beta'_ij is not certainly >= epsilon on the box (not in F3)"
    if not bool(A.lo(V[L.J]) >= delta):
        return "J is not certainly >= delta on the box (not in F3)"
    Phi, off = prepared.workspace.target.Phi, prepared.dynamics_offset
    xt = [A.make(x[k], x[k]) + _around(A, float(off[k])) for k in range(2)]
    px = [_around(A, float(Phi[r][0])) * xt[0] + _around(A, float(Phi[r][1])) * xt[1]
          for r in range(2)]
    N = V[L.gxJ[0]] * px[0] + V[L.gxJ[1]] * px[1]
    if not bool(A.lo(N) > 0):
        return "(grad_x J)^T Phi x is not certainly > 0 on the box"
    if not bool(A.lo(N) / A.hi(V[L.J]) >= arb(float(w["psi_dot_lower"]))):
        return "the recorded lower bound of d psi/dt is not re-proved"

    def sel(k, b):
        return 1.0

    def inv(k, b):
        return 1.0 / b

    Vy = ch._values(A, y + x, y + x, 0, full=True)
    Fy = compose.field(L, Vy, kappa, sel, inv)
    F = compose.field(L, V, kappa, sel, inv)
    Cd = compose.curvature(L, V, kappa, sel, inv)
    C = [[Cd[(min(a, b), max(a, b))] for b in range(n)] for a in range(n)]
    J = V[L.J]
    jac = [[(F[a] * V[L.gJ[b]] + C[a][b]) / J for b in range(n)] for a in range(n)]
    if not krawczyk_contains(Fy, jac, Y, y, qlo, qhi, A.make, A.lo, A.hi):
        return "Krawczyk's test does not prove a unique critical point of psi in the box"
    return ""


def recheck_moving_witness(witness: dict, prepared) -> str:
    """``""`` when the recorded critical point re-proves (see the module), else why not."""
    ws = prepared.workspace
    c = ws.certification
    try:
        x = [float.fromhex(v) for v in witness["x"]]
        if not _in_disc(prepared, x):
            return "x is not in the target region"
        ch = _Checker(navigation_region(prepared, delta=float(c.delta)))
        why = ""
        for A in (_Ball, _Ends):
            why = _one(ch, A, witness, prepared, float(ws.navigation.kappa), float(c.delta),
                       float(c.epsilon))
            if not why:
                return ""
        return why
    except (KeyError, TypeError, ValueError, ArgumentError) as err:
        return f"malformed witness ({err})"
