"""psi = log J - log(beta') / kappa: the navigation function's shape without its magnitudes.

On the interior of F' (``J > 0``, ``beta' > 0``), eq 27 gives

    phi^kappa = J^kappa / (J^kappa + beta') = sigmoid(kappa psi),    psi = log J - log(beta') / kappa,

so phi is a strictly increasing function of psi: both have the same critical points, the same
local minima and saddles and the same Morse index. With ``grad log beta' = sum grad beta'_ij /
beta'_ij`` (eq 34):

* critical points: ``kappa grad J = J grad log beta'``;
* curvature: ``kappa J^2 hess psi = kappa (J hess J - grad J grad J^T) - J^2 hess log beta'``.

The navigation certificate bounds these with *scaled* forms. For a set ``S`` of pair keys (the
shells a box touches), robot i's block is scaled by ``w_i = prod_{k in S, i in k} beta'_k > 0``
(``D_S = diag(w_i I_2)``; one product per block, so that two shells that vanish at once do not
cancel each other's terms):

* the field ``D_S (kappa grad J - J grad log beta')``: every ``grad beta'_k / beta'_k`` with
  ``k`` in ``S`` becomes ``grad beta'_k w_i / beta'_k``, a product, bounded on the shell;
* the curvature ``D_S (kappa J^2 hess psi) D_S``, likewise without division by the shells of S.

Every expression is composed from the SymPy model (:mod:`canav_verify.symbolic.model`);
:func:`check_psi_identities` verifies the two identities above symbolically and the composed
forms against ``sympy.diff`` of psi at 50 digits.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import mpmath
import sympy as sp

from canav_verify.errors import ArgumentError
from canav_verify.symbolic.functions import UnitX, UnitY, expand_units

__all__ = ["PsiIdentity", "PsiModel", "check_psi_identities", "psi_model"]


@dataclass(frozen=True)
class PsiModel:
    """psi and its scaled field and curvature for one :class:`~.model.Model`.

    Attributes
    ----------
    model : Model
    """

    model: object

    @property
    def kappa(self) -> sp.Symbol:
        """The gain of eq 27 (a positive symbol; the evaluators take it as an argument)."""
        return self.model.kappa

    @property
    def dim(self) -> int:
        """``2N``."""
        return self.model.dim

    @cached_property
    def pair_keys(self) -> tuple:
        """The pair keys of beta'_ij, in the model's order (bit k of a shell mask = key k)."""
        return self.model.pair_keys

    def keys_of(self, mask: int) -> tuple:
        """The pair keys in a shell mask (bit k set: ``pair_keys[k]`` is in S)."""
        if not isinstance(mask, int) or mask < 0 or mask >> len(self.pair_keys):
            raise ArgumentError(f"mask: must be an int in [0, 2**{len(self.pair_keys)}), "
                                f"got {mask!r}")
        return tuple(k for b, k in enumerate(self.pair_keys) if mask >> b & 1)

    def _w(self, keys, robot: int) -> sp.Expr:
        """``w_i = prod beta'_k`` over the keys of S that involve robot i (block i's scaling)."""
        return sp.Mul(*(self.model.beta_terms[k] for k in keys if robot in k))

    # ---- psi itself (witness, numerics) --------------------------------------------------------
    @cached_property
    def psi(self) -> sp.Expr:
        """``log J - log beta' / kappa`` (beta' as the sum of the logs of its factors)."""
        return sp.log(self.model.J) - self.model.log_beta / self.kappa

    @cached_property
    def grad_log_beta(self) -> tuple:
        """``grad_q log beta'`` (eq 34)."""
        return self.model.grad_beta_over_beta

    @cached_property
    def grad_psi(self) -> tuple:
        """``grad_q psi = grad J / J - grad log beta' / kappa`` (engine unit vectors)."""
        J = self.model.J
        return tuple(g / J - b / self.kappa
                     for g, b in zip(self.model.grad_q_J_engine, self.grad_log_beta, strict=True))

    @cached_property
    def hess_log_beta(self) -> sp.Matrix:
        """``hess_q log beta' = sum (hess beta'_ij / beta'_ij - g g^T / beta'_ij^2)``."""
        return self._hess_log_beta_scaled(())

    @cached_property
    def hess_psi(self) -> sp.Matrix:
        """``hess_q psi = (J hess J - grad J grad J^T) / J^2 - hess log beta' / kappa``."""
        m = self.model
        gJ = sp.Matrix(m.grad_q_J_engine)
        return (m.J * m.hess_q_J - gJ * gJ.T) / m.J**2 - self.hess_log_beta / self.kappa

    # ---- scaled forms ---------------------------------------------------------------------------
    def _grad_log_beta_scaled(self, keys) -> list:
        """``D_S grad log beta'`` without division by the shells of S (``D_S`` below)."""
        m = self.model
        out = [sp.Integer(0)] * self.dim
        for c in range(self.dim):
            i = c // 2
            w = self._w(keys, i)
            for k, gb in m.grad_beta_terms.items():
                if gb[c] == 0:
                    continue
                if k in keys:  # k involves robot i (gb[c] != 0): w_i / beta'_k is a product
                    out[c] += self._w([s for s in keys if s != k], i) * gb[c]
                else:
                    out[c] += w * gb[c] / m.beta_terms[k]
        return out

    def field(self, mask: int = 0) -> tuple:
        """``w_S (kappa grad J - J grad log beta')`` (2N components), S given by ``mask``."""
        keys = self.keys_of(mask)
        m = self.model
        gl = self._grad_log_beta_scaled(keys)
        return tuple(self.kappa * self._w(keys, c // 2) * g - m.J * b
                     for c, (g, b) in enumerate(zip(m.grad_q_J_engine, gl, strict=True)))

    def radial(self, robot: int, mask: int = 0) -> sp.Expr:
        """``e_j . field(mask)`` with ``e_j = (q_j - x)/||q_j - x||`` in robot j's block.

        ``UnitX(a)^2 + UnitY(a)^2`` is replaced by 1 (exact where ``a != 0``), so the sensing
        term's ``f'(n) e_j . e_j`` stays ``f'(n)`` on a box around ``q_j = x``, where J has its
        cone point (J is not differentiable there, and the field has no zero near it).
        """
        if not (isinstance(robot, int) and 0 <= robot < self.model.N):
            raise ArgumentError(f"robot: must be in 0..{self.model.N - 1}, got {robot!r}")
        m = self.model
        keys = self.keys_of(mask)
        qj = m.robot(robot)
        a = (qj[0] - m.x[0], qj[1] - m.x[1])
        ux, uy = UnitX(*a), UnitY(*a)
        i = 2 * robot
        gJ = m.grad_q_J_engine
        along = sp.expand(ux * gJ[i] + uy * gJ[i + 1])
        along = sp.expand(along.subs(ux**2, 1 - uy**2))
        gl = self._grad_log_beta_scaled(keys)
        return self.kappa * self._w(keys, robot) * along - m.J * (ux * gl[i] + uy * gl[i + 1])

    def _hess_log_beta_scaled(self, keys) -> sp.Matrix:
        """``D_S hess log beta' D_S`` without division by the shells of S."""
        m, n = self.model, self.dim
        H = sp.zeros(n, n)
        for k, b in m.beta_terms.items():
            gb = m.grad_beta_terms[k]
            for r in range(n):
                for c in range(n):
                    hk = sp.diff(gb[r], m.q[c])
                    if hk == 0 and (gb[r] == 0 or gb[c] == 0):
                        continue
                    i, j = r // 2, c // 2
                    if k in keys:  # k involves robots i and j here: w_i / beta'_k is a product
                        fa = self._w([s for s in keys if s != k], i)
                        fb = self._w([s for s in keys if s != k], j)
                        H[r, c] += fa * self._w(keys, j) * hk - fa * fb * gb[r] * gb[c]
                    else:
                        wij = self._w(keys, i) * self._w(keys, j)
                        H[r, c] += wij * (hk / b - gb[r] * gb[c] / b**2)
        return H

    def curvature(self, mask: int = 0) -> dict:
        """``D_S (kappa J^2 hess psi) D_S`` as ``{(a, b): expr}`` for ``a <= b``.

        ``kappa J^2 hess psi = kappa (J hess J - grad J grad J^T) - J^2 hess log beta'``;
        ``D_S = diag(w_i I_2)`` is positive, so a negative ``eta^T D C D eta`` is a negative
        value of C's quadratic form at ``D eta``.
        """
        keys = self.keys_of(mask)
        m = self.model
        gJ = m.grad_q_J_engine
        HL = self._hess_log_beta_scaled(keys)
        out = {}
        for a in range(self.dim):
            for b in range(a, self.dim):
                wij = self._w(keys, a // 2) * self._w(keys, b // 2)
                out[(a, b)] = (self.kappa * wij * (m.J * m.hess_q_J[a, b] - gJ[a] * gJ[b])
                               - m.J**2 * HL[a, b])
        return out


def psi_model(model) -> PsiModel:
    """The :class:`PsiModel` of a :class:`~.model.Model`."""
    if not hasattr(model, "beta_terms"):
        raise ArgumentError(f"model: must be a symbolic Model, got {type(model).__name__}")
    return PsiModel(model)


# ---- checked identities (for symbolic/derivation.md) --------------------------------------------
@dataclass(frozen=True)
class PsiIdentity:
    """One checked identity: ``name``, the statement, how it was checked and whether it holds."""

    name: str
    statement: str
    method: str
    holds: bool
    residual: float


def _sigmoid_identity() -> PsiIdentity:
    J, B, k = sp.symbols("J beta kappa", positive=True)
    psi = sp.log(J) - sp.log(B) / k
    lhs = J**k / (J**k + B)
    rhs = 1 / (1 + sp.exp(-k * psi))
    res = sp.simplify(sp.expand_log(sp.powsimp(sp.expand_power_exp(rhs)), force=True) - lhs)
    return PsiIdentity("phi^kappa = sigmoid(kappa psi)",
                       "J^kappa / (J^kappa + beta') = 1 / (1 + exp(-kappa psi)), "
                       "psi = log J - log(beta')/kappa (J, beta', kappa > 0)",
                       "sympy.simplify on positive symbols", res == 0, 0.0 if res == 0 else 1.0)


def _curvature_identity() -> PsiIdentity:
    z = sp.symbols("z0 z1", real=True)
    k = sp.Symbol("kappa", positive=True)
    J, B = sp.Function("J")(*z), sp.Function("B")(*z)
    psi = sp.log(J) - sp.log(B) / k
    ok = True
    for a in range(2):
        for b in range(2):
            lhs = k * J**2 * sp.diff(psi, z[a], z[b])
            rhs = (k * (J * sp.diff(J, z[a], z[b]) - sp.diff(J, z[a]) * sp.diff(J, z[b]))
                   - J**2 * sp.diff(sp.log(B), z[a], z[b]))
            ok &= sp.simplify(lhs - rhs) == 0
    return PsiIdentity("curvature of psi",
                       "kappa J^2 hess psi = kappa (J hess J - grad J grad J^T) "
                       "- J^2 hess log beta'",
                       "sympy.diff and simplify on undefined functions J(z), beta'(z)", ok,
                       0.0 if ok else 1.0)


def _model_residual(pm: PsiModel, point: dict, kappa) -> float:
    """Largest relative gap between the composed forms and ``sympy.diff`` of psi at 50 digits."""
    m = pm.model
    subs = {**point, pm.kappa: kappa}
    worst = mpmath.mpf(0)
    psi = expand_units(pm.psi)
    with mpmath.workdps(50):
        for a in range(pm.dim):
            d1 = sp.diff(psi, m.q[a])
            exact_g = sp.N(d1.subs(subs), 50)
            comp = sp.N(expand_units(pm.grad_psi[a]).subs(subs), 50)
            worst = max(worst, abs(mpmath.mpf(exact_g - comp)) / (1 + abs(mpmath.mpf(exact_g))))
            J = sp.N(m.J.subs(subs), 50)
            F0 = sp.N(expand_units(pm.field(0)[a]).subs(subs), 50)
            worst = max(worst, abs(mpmath.mpf(F0 - kappa * J * exact_g)) / (1 + abs(F0)))
        C = pm.curvature(0)
        for (a, b), e in C.items():
            h = sp.N(sp.diff(psi, m.q[a], m.q[b]).subs(subs), 50)
            J = sp.N(m.J.subs(subs), 50)
            c = sp.N(expand_units(e).subs(subs), 50)
            worst = max(worst, abs(mpmath.mpf(c - kappa * J**2 * h)) / (1 + abs(c)))
    return float(worst)


def check_psi_identities(model=None, point=None, kappa=sp.Rational(7, 2)) -> tuple:
    """Check the identities of psi (see the module docstring).

    Parameters
    ----------
    model : Model, optional
        When given, also check the composed grad psi, field and curvature against
        ``sympy.diff`` of psi at ``point`` (a dict symbol -> exact value) at 50 digits.
    point : dict, optional
    kappa : sympy.Rational

    Returns
    -------
    tuple of PsiIdentity
    """
    out = [_sigmoid_identity(), _curvature_identity()]
    if model is not None:
        if point is None:
            raise ArgumentError("point: give a point {symbol: value} with a model")
        r = _model_residual(psi_model(model), point, kappa)
        out.append(PsiIdentity("composed forms of psi",
                               "grad psi, kappa J grad psi = kappa grad J - J grad log beta' and "
                               "kappa J^2 hess psi as composed from the model equal sympy.diff "
                               "of psi", "evalf at 50 digits at a point of F'", r < 1e-40, r))
    return tuple(out)
