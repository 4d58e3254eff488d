"""The SymPy model of the paper: J (eqs 14/51), beta' (eq 13), phi (eq 27) and their derivatives.

Index convention: robots ``0..N-1``, obstacles ``N..N+M'-1``, the workspace boundary ``N+M'``;
pair keys ``(i, j)`` with ``i < j``, 0-based. ``build_model(spec)`` returns a frozen
:class:`Model`; every expression is built on first access and cached (never recomputed).
Gradients and Hessians are composed from their pieces (chain rule on norms, product rule on
beta', eqs 28 and 38 for phi) rather than by differentiating phi blindly, which keeps the model
cheap to build for N = 4, M' = 8. The tests check every composed form against ``sympy.diff``,
``evalf`` at 50 digits and finite differences.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from canav_verify.errors import ArgumentError
from canav_verify.symbolic import _terms
from canav_verify.symbolic.functions import UnitX, UnitY
from canav_verify.symbolic.spec import ModelSpec, exact


def _zero_vector(n):
    return [sp.Integer(0)] * n


@dataclass(frozen=True)
class Model:
    """Expressions of the model for one :class:`ModelSpec` (build with :func:`build_model`).

    Attributes
    ----------
    spec : ModelSpec
    q : tuple of sympy.Symbol
        ``(q0x, q0y, q1x, ...)``, real.
    x : tuple of sympy.Symbol
        ``(xx, xy)``, the target, real.
    kappa, delta, eps : sympy.Symbol
        Positive tuning parameters of eqs 27, 18/22 and 21.
    """

    spec: ModelSpec
    q: tuple
    x: tuple
    kappa: sp.Symbol
    delta: sp.Symbol
    eps: sp.Symbol

    # ---- indexing ---------------------------------------------------------------------------
    @property
    def N(self) -> int:
        """Number of robots."""
        return self.spec.n_robots

    @property
    def dim(self) -> int:
        """``2N``, the dimension of ``q``."""
        return 2 * self.N

    def robot(self, i: int) -> tuple:
        """``q_i`` as a pair of symbols."""
        return (self.q[2 * i], self.q[2 * i + 1])

    @property
    def symbols(self) -> tuple:
        """Every free symbol of the configuration: ``q`` then ``x``."""
        return (*self.q, *self.x)

    @cached_property
    def pair_keys(self) -> tuple:
        """Keys ``(i, j)`` of beta'_ij: robot pairs, robot-obstacle pairs, robot-boundary."""
        N, B = self.N, self.spec.boundary_index
        return tuple((i, j) for i in range(N) for j in range(i + 1, B + 1))

    @cached_property
    def robot_pairs(self) -> tuple:
        """Keys ``(i, j)`` with ``i < j < N``."""
        return tuple((i, j) for i, j in self.pair_keys if j < self.N)

    def _check_pair(self, key, name="key"):
        if key not in self.pair_keys:
            raise ArgumentError(f"{name}: {key!r} is not a pair key (i, j), i < N, i < j <= N+M'")

    # ---- objective (eqs 14, 15, 51) -------------------------------------------------------------
    @cached_property
    def _sensing_terms(self) -> tuple:
        s = self.spec
        w = sp.Integer(1) if s.receiver == "packet-dropping" else s.alpha_value
        return tuple(_terms.sensing_term(self.robot(j), self.x, j, s.r_s, w) for j in range(self.N))

    @cached_property
    def _pair_terms(self) -> dict:
        s = self.spec
        return {(i, j): _terms.pair_term(self.robot(i), self.robot(j), i, j, s.nu, s.d[(i, j)])
                for i, j in self.robot_pairs}

    @cached_property
    def _radials(self) -> tuple:
        return (*self._sensing_terms, *self._pair_terms.values())

    @cached_property
    def _noise_terms(self) -> tuple:
        """``sigma_j^2(q_j)`` per robot (eq 50), empty unless the noise receiver has one."""
        s = self.spec
        if s.receiver != "communication-noise" or s.sigma2 is None:
            return ()
        return tuple(sp.sympify(s.sigma2(*self.robot(j))) for j in range(self.N))

    @cached_property
    def sensing(self) -> sp.Expr:
        """First sum of eq 14 (packet dropping) or eq 51's sum of f (communication noise)."""
        return sp.Add(*(t.f for t in self._sensing_terms), *self._noise_terms)

    @cached_property
    def g(self) -> dict:
        """``g_ij(||q_i - q_j||) = nu * Max(0, d_ij - r)^3`` per robot pair (eq 15)."""
        return {k: t.f for k, t in self._pair_terms.items()}

    @cached_property
    def g_piecewise(self) -> dict:
        """eq 15 as printed, a Piecewise in ``r = ||q_i - q_j||`` (for the identity check)."""
        out = {}
        for k, t in self._pair_terms.items():
            r = sp.sqrt(t.n2)
            dij = self.spec.d[k]
            out[k] = sp.Piecewise((self.spec.nu * (dij - r) ** 3, r < dij), (0, True))
        return out

    @cached_property
    def J(self) -> sp.Expr:
        """The objective of eq 14 (or eq 51 for the communication-noise receiver)."""
        return self.sensing + sp.Add(*self.g.values())

    def objective_noise(self, f) -> sp.Expr:
        """eq 51 with a pluggable ``f``: ``sum_j f(q_j, x) + sum_{i<j} g_ij``.

        Parameters
        ----------
        f : callable ``((qx, qy), (xx, xy)) -> sympy.Expr``
        """
        if not callable(f):
            raise ArgumentError(f"f: must be a callable (q_j, x) -> expr, got {f!r}")
        return sp.Add(*(sp.sympify(f(self.robot(j), self.x)) for j in range(self.N)),
                      *self.g.values())

    # ---- gradients and Hessians of J ----------------------------------------------------------
    def _grad(self, engine: bool, wrt_x: bool) -> tuple:
        out = _zero_vector(2 if wrt_x else self.dim)
        for t in self._radials:
            u = t.unit_engine if engine else t.unit_plain
            if wrt_x:
                places = ((0, t.x_sign),) if t.x_sign else ()
            else:
                places = t.blocks
            for k, sgn in places:
                out[2 * k] += sgn * t.f1 * u[0]
                out[2 * k + 1] += sgn * t.f1 * u[1]
        if not wrt_x:
            for j, e in enumerate(self._noise_terms):
                out[2 * j] += sp.diff(e, self.q[2 * j])
                out[2 * j + 1] += sp.diff(e, self.q[2 * j + 1])
        return tuple(out)

    @cached_property
    def grad_q_J(self) -> tuple:
        """``grad_q J`` (eq 16: A + B), plain algebra (``a / ||a||``)."""
        return self._grad(engine=False, wrt_x=False)

    @cached_property
    def grad_x_J(self) -> tuple:
        """``grad_x J``, plain algebra."""
        return self._grad(engine=False, wrt_x=True)

    @cached_property
    def grad_q_J_engine(self) -> tuple:
        """``grad_q J`` with every direction written as UnitX/UnitY (bounded everywhere)."""
        return self._grad(engine=True, wrt_x=False)

    @cached_property
    def grad_x_J_engine(self) -> tuple:
        """``grad_x J`` with UnitX/UnitY directions."""
        return self._grad(engine=True, wrt_x=True)

    def _block_terms(self, wrt_x: bool) -> list:
        blocks = [[] for _ in range(1 if wrt_x else self.N)]
        for t in self._radials:
            places = (((0, t.x_sign),) if t.x_sign else ()) if wrt_x else t.blocks
            for k, sgn in places:
                blocks[k].append((sgn * t.f1, t.unit_engine, True))
        if not wrt_x:
            for j, e in enumerate(self._noise_terms):
                v = (sp.diff(e, self.q[2 * j]), sp.diff(e, self.q[2 * j + 1]))
                blocks[j].append((sp.Integer(1), v, False))
        return blocks

    @cached_property
    def grad_q_J_norm2_engine(self) -> sp.Expr:
        """``||grad_q J||^2`` expanded with unit-vector dot products (``|u|^2 = 1`` exactly)."""
        return sp.Add(*(_terms.norm2_of_terms(b) for b in self._block_terms(wrt_x=False)))

    @cached_property
    def grad_x_J_norm2_engine(self) -> sp.Expr:
        """``||grad_x J||^2`` expanded with unit-vector dot products."""
        return _terms.norm2_of_terms(self._block_terms(wrt_x=True)[0])

    @cached_property
    def hess_q_J(self) -> sp.Matrix:
        """``hess_q J`` (2N x 2N), composed from the radial terms (eqs 20, 43)."""
        H = sp.zeros(self.dim, self.dim)
        for t in self._radials:
            loc = t.hess_local()
            for k, sk in t.blocks:
                for l, sl in t.blocks:
                    for p in range(2):
                        for r in range(2):
                            H[2 * k + p, 2 * l + r] += sk * sl * loc[p][r]
        for j, e in enumerate(self._noise_terms):
            v = self.robot(j)
            for p in range(2):
                ep = sp.diff(e, v[p])  # one variable at a time: diff(e, x, x) takes SymPy's
                for r in range(2):  # n-times path, 20x slower on eq 51's sigma^2
                    H[2 * j + p, 2 * j + r] += sp.diff(ep, v[r])
        return H

    # ---- obstacle function (eqs 7, 13, 31, 34) ------------------------------------------------
    def centre(self, j: int) -> tuple:
        """Centre of robot, obstacle or boundary ``j`` (the boundary's is the origin)."""
        N, M = self.N, self.spec.n_obstacles
        if 0 <= j < N:
            return self.robot(j)
        if N <= j < N + M:
            cx, cy, _ = self.spec.obstacles[j - N]
            return (cx, cy)
        if j == N + M:
            return (sp.Integer(0), sp.Integer(0))
        raise ArgumentError(f"j: index {j} out of range 0..{N + M}")

    @cached_property
    def beta_terms(self) -> dict:
        """``beta'_ij`` per pair key (eq 7 with real and virtual obstacles, eq 13)."""
        s, N, B = self.spec, self.N, self.spec.boundary_index
        out = {}
        for i, j in self.pair_keys:
            qi = self.robot(i)
            if j == B:
                out[(i, j)] = (s.R - s.robot_radii[i]) ** 2 - qi[0] ** 2 - qi[1] ** 2
            else:
                c = self.centre(j)
                rj = s.robot_radii[j] if j < N else s.obstacles[j - N][2]
                rr = s.robot_radii[i] + rj
                out[(i, j)] = (qi[0] - c[0]) ** 2 + (qi[1] - c[1]) ** 2 - rr**2
        return out

    @cached_property
    def grad_beta_terms(self) -> dict:
        """``grad_q beta'_ij`` per pair key (eq 31), as 2N-tuples."""
        return {k: tuple(sp.diff(b, v) for v in self.q) for k, b in self.beta_terms.items()}

    def _pairs_of(self, i: int) -> tuple:
        return tuple(k for k in self.pair_keys if i in k)

    @cached_property
    def beta(self) -> sp.Expr:
        """``beta'`` of eq 13, the (unexpanded) product of the pair terms."""
        return sp.Mul(*self.beta_terms.values())

    @cached_property
    def log_beta(self) -> sp.Expr:
        """``log beta' = sum log beta'_ij`` (finite where beta' underflows doubles)."""
        return sp.Add(*(sp.log(b) for b in self.beta_terms.values()))

    def beta_bar(self, key) -> sp.Expr:
        """``beta'`` without the factor ``beta'_key`` (the bar-beta of eqs 39-42)."""
        self._check_pair(key)
        return sp.Mul(*(b for k, b in self.beta_terms.items() if k != key))

    @cached_property
    def grad_beta_over_beta(self) -> tuple:
        """``grad_q beta' / beta' = sum grad beta'_ij / beta'_ij`` (eq 34), per component."""
        out = _zero_vector(self.dim)
        for k, gb in self.grad_beta_terms.items():
            for c in range(self.dim):
                if gb[c] != 0:
                    out[c] += gb[c] / self.beta_terms[k]
        return tuple(out)

    @cached_property
    def grad_q_beta(self) -> tuple:
        """``grad_q beta'`` by the product rule (no division: exact on the boundary)."""
        out = _zero_vector(self.dim)
        for k, gb in self.grad_beta_terms.items():
            bar = None
            for c in range(self.dim):
                if gb[c] != 0:
                    bar = self.beta_bar(k) if bar is None else bar
                    out[c] += gb[c] * bar
        return tuple(out)

    @cached_property
    def grad_beta_norm_over_beta(self) -> sp.Expr:
        """``||grad_q beta'|| / beta'`` via eq 34 (the quantity of eq 35), inside F."""
        return sp.sqrt(sp.Add(*(c**2 for c in self.grad_beta_over_beta)))

    @cached_property
    def grad_beta_ij_norm_over_beta_ij(self) -> dict:
        """``||grad_q beta'_ij|| / beta'_ij`` per pair key (the summands of eq 35)."""
        return {k: sp.sqrt(sp.Add(*(c**2 for c in gb))) / self.beta_terms[k]
                for k, gb in self.grad_beta_terms.items()}

    @cached_property
    def hess_q_beta(self) -> sp.Matrix:
        """``hess_q beta' = beta' (hess log beta' + G G^T)``, ``G`` of eq 34 (inside F)."""
        G = sp.Matrix(self.grad_beta_over_beta)
        H = G * G.T
        for k, b in self.beta_terms.items():
            gb = sp.Matrix(self.grad_beta_terms[k])
            Hk = sp.Matrix([[sp.diff(gb[a], self.q[c]) for c in range(self.dim)]
                            for a in range(self.dim)])
            H += Hk / b - gb * gb.T / b**2
        return self.beta * H

    # ---- navigation function (eqs 27, 28, 38, 47) ----------------------------------------------
    @cached_property
    def _D(self) -> sp.Expr:
        return self.J**self.kappa + self.beta

    @cached_property
    def phi(self) -> sp.Expr:
        """``phi = J / (J^kappa + beta')^(1/kappa)`` (eq 27)."""
        return self.J / self._D ** (1 / self.kappa)

    @cached_property
    def grad_q_phi(self) -> tuple:
        """``(kappa beta' grad J - J grad beta') / (kappa D^(1 + 1/kappa))`` (eq 28)."""
        k, D = self.kappa, self._D
        den = k * D ** (1 + 1 / k)
        return tuple((k * self.beta * gj - self.J * gb) / den
                     for gj, gb in zip(self.grad_q_J, self.grad_q_beta, strict=True))

    @cached_property
    def grad_x_phi(self) -> tuple:
        """``beta' grad_x J / (J^kappa + beta')^(1 + 1/kappa)`` (eq 47)."""
        den = self._D ** (1 + 1 / self.kappa)
        return tuple(self.beta * gx / den for gx in self.grad_x_J)

    @cached_property
    def hess_q_phi(self) -> sp.Matrix:
        """``hess_q phi`` everywhere in F, composed from the pieces (direct form).

        With ``n = kappa beta' grad J - J grad beta'`` (the numerator of eq 28) and
        ``D = J^kappa + beta'``: ``hess phi = jac(n) / (kappa D^(1+1/kappa))
        - (1 + 1/kappa) n grad(D)^T / (kappa D^(2+1/kappa))``, symmetrised.
        """
        k, D, J, b = self.kappa, self._D, self.J, self.beta
        gJ, gb = sp.Matrix(self.grad_q_J), sp.Matrix(self.grad_q_beta)
        num = k * b * gJ - J * gb
        jac = k * gJ * gb.T + k * b * self.hess_q_J - gb * gJ.T - J * self.hess_q_beta
        gD = k * J ** (k - 1) * gJ + gb
        M = jac / (k * D ** (1 + 1 / k)) - (1 + 1 / k) * num * gD.T / (k * D ** (2 + 1 / k))
        return (M + M.T) / 2

    @cached_property
    def hess_q_phi_critical(self) -> sp.Matrix:
        """eq 38: ``hess phi`` at a critical point of phi (only valid there)."""
        k, D, J, b = self.kappa, self._D, self.J, self.beta
        gb = sp.Matrix(self.grad_q_beta)
        num = k * b * self.hess_q_J + (1 - 1 / k) * (J / b) * gb * gb.T - J * self.hess_q_beta
        return num / (k * D ** (1 + 1 / k))

    # ---- Lemma 1 (eq 18) ------------------------------------------------------------------------
    def _h(self, weight) -> sp.Expr:
        out = []
        for i in range(self.N):
            terms = []
            for key, t in self._pair_terms.items():
                if i in key:
                    sgn = 1 if key[0] == i else -1  # r_hat_ij = (q_i - q_j)/||.|| (eq 18)
                    terms.append((sgn * weight(key, t), t.unit_engine, True))
            out.append(_terms.norm2_of_terms(terms))
        return sp.Add(*out)

    def h_printed(self, delta=None) -> sp.Expr:
        """eq 18 as printed: ``sum_i ||sum_{j in N_i} (d_ij - r_ij)^2 r_hat_ij||^2``.

        Only pairs with ``||q_i - q_j|| <= d_ij - delta`` (the set D(q) of Lemma 1) enter, through
        the indicator ``Heaviside(d_ij - delta - r_ij, 1)``.
        """
        delta = self.delta if delta is None else exact(delta, "delta")  # 0.3 -> 3/10

        def w(key, t):
            r = sp.sqrt(t.n2)
            dij = self.spec.d[key]
            return sp.Heaviside(dij - delta - r, 1) * (dij - r) ** 2

        return self._h(w)

    @cached_property
    def h_active(self) -> sp.Expr:
        """Like :meth:`h_printed` with every pair closer than ``d_ij`` (what B really sums)."""
        return self._h(lambda key, t: sp.Max(0, self.spec.d[key] - sp.sqrt(t.n2)) ** 2)

    # ---- Lemma 5 (eqs 37, 41, 42) ---------------------------------------------------------------
    def _check_obstacle_pair(self, i, j):
        N, M = self.N, self.spec.n_obstacles
        if not (0 <= i < N and N <= j < N + M):
            raise ArgumentError(f"(i, j): Lemma 5 needs a robot i < {N} and an obstacle "
                                f"{N} <= j < {N + M}, got ({i}, {j})")

    def lambda_ij(self, i: int, j: int) -> tuple:
        """``lambda_ij = (q_i - q_j)^perp / ||.||`` written with UnitX/UnitY (eq 37)."""
        self._check_obstacle_pair(i, j)
        qi, c = self.robot(i), self.centre(j)
        a = (qi[0] - c[0], qi[1] - c[1])
        return (-UnitY(*a), UnitX(*a))

    def eta(self, i: int, j: int) -> tuple:
        """eq 37: ``lambda_ij`` in the block of robot i, zeros elsewhere (2N-tuple)."""
        lam = self.lambda_ij(i, j)
        out = _zero_vector(self.dim)
        out[2 * i], out[2 * i + 1] = lam
        return tuple(out)

    def _quad_i(self, i, lam, H) -> sp.Expr:
        """``eta^T H eta`` for eta supported on robot i's block."""
        b = 2 * i
        return (lam[0] ** 2 * H[b, b] + 2 * lam[0] * lam[1] * H[b, b + 1]
                + lam[1] ** 2 * H[b + 1, b + 1])

    def _lemma5_pieces(self, i, j):
        key = (i, j)
        lam = self.lambda_ij(i, j)
        gJ = self.grad_q_J_engine
        gJ2 = self.grad_q_J_norm2_engine
        others = [k for k in self._pairs_of(i) if k != key]
        bbar = self.beta_bar(key)
        # grad bar-beta / bar-beta on robot i's block, and the scalar blocks of hess beta'_kl
        Gi = [sp.Add(*(self.grad_beta_terms[k][2 * i + p] / self.beta_terms[k] for k in others))
              for p in range(2)]
        lamG = lam[0] * Gi[0] + lam[1] * Gi[1]
        # eq 31: hess beta'_kl is c * I on robot i's block (c = 2, or -2 for the boundary)
        quad_H_kl = sp.Add(*(sp.diff(self.beta_terms[k], self.q[2 * i], 2) / self.beta_terms[k]
                             - (lam[0] * self.grad_beta_terms[k][2 * i]
                                + lam[1] * self.grad_beta_terms[k][2 * i + 1]) ** 2
                             / self.beta_terms[k] ** 2 for k in others))
        return dict(
            lam=lam, bbar=bbar, lam_grad_bbar=bbar * lamG,
            quad_H_bbar=bbar * (quad_H_kl + lamG**2),
            quad_H_J=self._quad_i(i, lam, self.hess_q_J),
            gbij_dot_gJ=sp.Add(*(self.grad_beta_terms[key][c] * gJ[c] for c in range(self.dim))),
            gbbar_dot_gJ=bbar * sp.Add(*(
                self.grad_beta_terms[k][c] / self.beta_terms[k] * gJ[c]
                for k in self.pair_keys if k != key for c in range(self.dim)
                if self.grad_beta_terms[k][c] != 0)),
            gJ2=gJ2)

    def Gamma(self, i: int, j: int) -> sp.Expr:
        """eq 42: ``J bar-beta eta^T [-hess beta'_ij + (grad beta'_ij . grad J / ||grad J||^2)
        hess J] eta`` for robot i and obstacle j (eq 31: ``eta^T hess beta'_ij eta = 2``)."""
        self._check_obstacle_pair(i, j)
        p = self._lemma5_pieces(i, j)
        return self.J * p["bbar"] * (-2 + p["gbij_dot_gJ"] / p["gJ2"] * p["quad_H_J"])

    def Xi(self, i: int, j: int, *, as_printed: bool = True) -> sp.Expr:
        """eq 42's Xi for robot i and obstacle j.

        Parameters
        ----------
        as_printed : bool
            ``True``: as printed, with ``(1 - 1/kappa) (J / beta'_ij) (eta . grad beta'_ij)^2``,
            which is identically 0 (eta is orthogonal to grad beta'_ij). ``False``: with the term
            that the expansion of eq 38 really produces,
            ``(1 - 1/kappa) (J / bar-beta) (eta . grad bar-beta)^2`` (see the eq 39/41 checks).
        """
        self._check_obstacle_pair(i, j)
        p = self._lemma5_pieces(i, j)
        k, J = self.kappa, self.J
        first = J * p["gbbar_dot_gJ"] / p["gJ2"] * p["quad_H_J"]
        if as_printed:
            # eta . grad beta'_ij = lambda . 2 (q_i - q_j) = 0 by eq 37
            middle = sp.Integer(0)
        else:
            middle = (1 - 1 / k) * J / p["bbar"] * p["lam_grad_bbar"] ** 2
        return first + middle - J * p["quad_H_bbar"]


def build_model(spec: ModelSpec) -> Model:
    """Build the :class:`Model` of ``spec`` (expressions are created lazily and cached).

    Parameters
    ----------
    spec : ModelSpec

    Returns
    -------
    Model
    """
    if not isinstance(spec, ModelSpec):
        raise ArgumentError(f"spec: must be a ModelSpec, got {type(spec).__name__}")
    q = tuple(sp.Symbol(f"q{i}{c}", real=True) for i in range(spec.n_robots) for c in "xy")
    x = (sp.Symbol("xx", real=True), sp.Symbol("xy", real=True))
    return Model(spec=spec, q=q, x=x, kappa=sp.Symbol("kappa", positive=True),
                 delta=sp.Symbol("delta", positive=True), eps=sp.Symbol("eps", positive=True))
