"""Code generation from the SymPy model: vectorized numpy evaluators and 50-digit mpmath ones.

Nothing downstream retypes a formula: the simulator and the bound engine call what is generated
here from :class:`~canav_verify.symbolic.model.Model`. The numpy code is produced by
``sympy.lambdify`` with common-subexpression elimination and a printer that writes ``Max`` as
``numpy.maximum``, small integer powers as products, ``Heaviside`` as ``numpy.heaviside`` and
``erfc`` as ``scipy.special.erfc`` (vectorized);
``UnitX(a, b)`` is inlined as ``a / max(||(a, b)||, |a|, |b|, tiny)`` (one division; the value
of :func:`unit_x` unless ``a^2 + b^2`` underflows, and in [-1, 1] always) so that CSE shares the
norm with J's; the module functions remain the fallback. The generated source is kept on the evaluator
(``.source``) for inspection. The log-space evaluator of phi lives in :mod:`.logphi` (which
imports this module; this module imports nothing of it).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mpmath
import numpy as np
import scipy.special
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from canav_verify.errors import ArgumentError
from canav_verify.symbolic.functions import UnitX, UnitY
from canav_verify.symbolic.model import Model

_TINY = np.finfo(float).tiny


def unit_x(ax, ay):
    """Numpy ``UnitX``: ``ax / ||(ax, ay)||``, 0 where the norm is 0, never a warning."""
    return ax / np.maximum(np.hypot(ax, ay), _TINY)


def unit_y(ax, ay):
    """Numpy ``UnitY``: ``ay / ||(ax, ay)||``, 0 where the norm is 0."""
    return ay / np.maximum(np.hypot(ax, ay), _TINY)


def _mp_unit(component):
    def f(ax, ay):
        n = mpmath.sqrt(ax * ax + ay * ay)
        return mpmath.mpf(0) if n == 0 else (ax, ay)[component] / n
    return f


def dirac_delta(t, k=0):
    """SymPy's ``DiracDelta(t, k)`` where it comes from differentiating a kink (eq 51's SNR):
    0 away from ``t = 0``, NaN at it (no value: the witness search skips the point)."""
    t = np.asarray(t, dtype=float)
    return np.where(t == 0.0, np.nan, 0.0)


NUMPY_UNITS = {"UnitX": unit_x, "UnitY": unit_y, "erfc": scipy.special.erfc,
               "DiracDelta": dirac_delta}
"""Module functions of the generated numpy code; ``erfc`` (the communication-noise receiver's
BER, eq 12) is SciPy's ufunc: lambdify's default binds it to the scalar ``math.erfc``;
``DiracDelta`` (the derivatives of eq 51's kinks) is :func:`dirac_delta`."""
MPMATH_UNITS = {"UnitX": _mp_unit(0), "UnitY": _mp_unit(1)}


class _Printer(NumPyPrinter):
    """NumPy printer with fast forms of the operations the model uses."""

    def _print_Max(self, expr):
        out = self._print(expr.args[0])
        for a in expr.args[1:]:
            out = f"numpy.maximum({out}, {self._print(a)})"
        return out

    def _print_Min(self, expr):
        out = self._print(expr.args[0])
        for a in expr.args[1:]:
            out = f"numpy.minimum({out}, {self._print(a)})"
        return out

    def _print_SafeNorm(self, expr):
        a, b, n = (self._print(v) for v in expr.args)
        return (f"numpy.maximum(numpy.maximum({n}, abs({a})), "
                f"numpy.maximum(abs({b}), {float(_TINY)!r}))")

    def _print_SafeDiv(self, expr):
        a, m = (self._print(v) for v in expr.args)
        return f"(({a})/({m}))"

    def _print_Heaviside(self, expr):
        h0 = expr.args[1] if len(expr.args) > 1 else sp.S.Half
        return f"numpy.heaviside({self._print(expr.args[0])}, {float(h0)!r})"

    def _print_Pow(self, expr, rational=False):
        b, e = expr.base, expr.exp
        bs = self.parenthesize(b, 1000, strict=True)  # atoms bare, the rest in parentheses
        if e.is_Integer and 2 <= int(e) <= 4:
            return "*".join([bs] * int(e))
        if e == -1:
            return f"1/{bs}"
        if e.is_Integer and -4 <= int(e) <= -2:
            return "1/(" + "*".join([bs] * -int(e)) + ")"
        if e == sp.S.Half:
            return f"numpy.sqrt({self._print(b)})"
        if e == -sp.S.Half:
            return f"1/numpy.sqrt({self._print(b)})"
        if e == sp.Rational(3, 2):
            return f"({bs}*numpy.sqrt({self._print(b)}))"
        if e == sp.Rational(-3, 2):
            return f"1/({bs}*numpy.sqrt({self._print(b)}))"
        return super()._print_Pow(expr, rational=rational)


def _names():
    return {
        "sensing": lambda m: m.sensing,
        "J": lambda m: m.J,
        "g": lambda m: m.g,
        "grad_q_J": lambda m: m.grad_q_J,
        "grad_x_J": lambda m: m.grad_x_J,
        "grad_q_J_engine": lambda m: m.grad_q_J_engine,
        "grad_x_J_engine": lambda m: m.grad_x_J_engine,
        "grad_q_J_norm2_engine": lambda m: m.grad_q_J_norm2_engine,
        "grad_x_J_norm2_engine": lambda m: m.grad_x_J_norm2_engine,
        "hess_q_J": lambda m: m.hess_q_J,
        "beta_terms": lambda m: m.beta_terms,
        "beta": lambda m: m.beta,
        "log_beta": lambda m: m.log_beta,
        "grad_beta_over_beta": lambda m: m.grad_beta_over_beta,
        "grad_q_beta": lambda m: m.grad_q_beta,
        "grad_beta_norm_over_beta": lambda m: m.grad_beta_norm_over_beta,
        "grad_beta_ij_norm_over_beta_ij": lambda m: m.grad_beta_ij_norm_over_beta_ij,
        "hess_q_beta": lambda m: m.hess_q_beta,
        "phi": lambda m: m.phi,
        "grad_q_phi": lambda m: m.grad_q_phi,
        "grad_x_phi": lambda m: m.grad_x_phi,
        "hess_q_phi": lambda m: m.hess_q_phi,
        "hess_q_phi_critical": lambda m: m.hess_q_phi_critical,
        "h_active": lambda m: m.h_active,
        "h_printed": lambda m: m.h_printed(),
    }


EXPRESSION_NAMES = tuple(_names())
"""Names :func:`numpy_evaluator` accepts (attributes of :class:`Model`)."""


def flatten(value):
    """``(flat list of exprs, shape, keys)`` of a model value (expr, tuple, Matrix or dict)."""
    if isinstance(value, dict):
        keys = tuple(value)
        return [sp.sympify(value[k]) for k in keys], (len(keys),), keys
    if isinstance(value, sp.MatrixBase):
        return list(value), value.shape, None
    if isinstance(value, tuple):
        return [sp.sympify(v) for v in value], (len(value),), None
    return [sp.sympify(value)], (), None


def model_values(model: Model, names) -> dict:
    """The model's values for ``names`` (validated against :data:`EXPRESSION_NAMES`)."""
    if isinstance(names, str):
        names = (names,)
    table = _names()
    names = tuple(names)
    if not names:
        raise ArgumentError("names: give at least one expression name")
    for n in names:
        if n not in table:
            raise ArgumentError(f"names: unknown expression {n!r}; known: {EXPRESSION_NAMES}")
    return {n: table[n](model) for n in names}


@dataclass(frozen=True)
class NumpyEvaluator:
    """A compiled, vectorized evaluator of some of the model's expressions.

    Call it with ``q`` of shape ``(batch, 2N)`` and ``x`` of shape ``(batch, 2)`` (or ``(2,)``),
    plus ``kappa``/``delta`` where the expressions need them (scalars or shape ``(batch,)``).
    It returns a dict ``name -> array`` of shape ``(batch, *shape)``.

    Attributes
    ----------
    names : tuple of str
    shapes : dict
        ``name -> shape`` of one evaluation (``()`` scalar, ``(2N,)``, ``(2N, 2N)``, ...).
    keys : dict
        ``name -> pair keys`` for the values that are per-pair mappings (``beta_terms``, ...).
    parameters : tuple of str
        Extra keyword arguments needed (``"kappa"``, ``"delta"``).
    source : str
        The generated Python code.
    """

    names: tuple
    shapes: dict
    keys: dict
    parameters: tuple
    n_robots: int
    source: str = field(repr=False)
    _fn: Callable = field(repr=False, compare=False)

    def __call__(self, q, x, **params) -> dict:
        q = np.asarray(q, dtype=float)
        x = np.asarray(x, dtype=float)
        if q.ndim != 2 or q.shape[1] != 2 * self.n_robots:
            raise ArgumentError(f"q: expected shape (batch, {2 * self.n_robots}), got {q.shape}")
        batch = q.shape[0]
        if x.shape == (2,):
            x = np.broadcast_to(x, (batch, 2))
        if x.shape != (batch, 2):
            raise ArgumentError(f"x: expected shape ({batch}, 2) or (2,), got {x.shape}")
        unknown = set(params) - set(self.parameters)
        if unknown:
            raise ArgumentError(f"{sorted(unknown)[0]}: not a parameter of this evaluator "
                                f"(needs {self.parameters})")
        extra = []
        for p in self.parameters:
            if params.get(p) is None:
                raise ArgumentError(f"{p}: required by {self.names}")
            v = np.asarray(params[p], dtype=float)
            if v.shape not in ((), (batch,)):
                raise ArgumentError(f"{p}: expected a scalar or shape ({batch},), got {v.shape}")
            extra.append(v)
        flat = self._fn(*q.T, *x.T, *extra)
        out, pos = {}, 0
        for n in self.names:
            shape = self.shapes[n]
            size = int(np.prod(shape, dtype=int))
            cols = [np.broadcast_to(np.asarray(v, dtype=float), (batch,))
                    for v in flat[pos:pos + size]]
            pos += size
            if shape == ():
                out[n] = np.array(cols[0])
            else:
                out[n] = np.stack(cols, axis=-1).reshape((batch, *shape))
        return out


class SafeNorm(sp.Function):
    """``SafeNorm(a, b, n) = max(n, |a|, |b|, tiny)`` for ``n = sqrt(a^2 + b^2)``: equal to n
    unless ``a^2 + b^2`` underflows (``||a|| < ~1e-154``, where the direction is then only
    approximate), and always ``>= |a|, |b|`` and ``> 0`` (so ``a / SafeNorm`` is in [-1, 1])."""

    nargs = 3


class SafeDiv(sp.Function):
    """``SafeDiv(a, m) = a / m``, printed as one division (so that ``|a| <= m`` keeps the
    quotient in [-1, 1] whatever factor CSE multiplies it by), never simplified away."""

    nargs = 2


def _inline_units(e: sp.Expr) -> sp.Expr:
    """``UnitX(a, b) -> SafeDiv(a, SafeNorm(a, b, ||(a, b)||))``: in [-1, 1], no warning at 0,
    and CSE shares the norm with the ``||a||`` that J already computes."""
    def rep(u):
        a, b = u.args
        return SafeDiv(a if isinstance(u, UnitX) else b, SafeNorm(a, b, sp.sqrt(a**2 + b**2)))

    return e.replace(lambda t: isinstance(t, (UnitX, UnitY)), rep)


def _free_check(model, exprs):
    allowed = {*model.q, *model.x, model.kappa, model.delta}
    free = set().union(*(e.free_symbols for e in exprs))
    bad = free - allowed
    if bad:
        raise ArgumentError(f"model: the spec has free parameters {sorted(map(str, bad))}; "
                            "substitute numbers first (ModelSpec.substitute)")
    return tuple(p for p in ("kappa", "delta") if getattr(model, p) in free)


def numpy_evaluator(model: Model, names: str | Sequence[str], *, cse: bool = True
                    ) -> NumpyEvaluator:
    """Compile ``names`` (see :data:`EXPRESSION_NAMES`) of ``model`` into one numpy function.

    Parameters
    ----------
    model : Model
        A model of a numeric spec.
    names : str or sequence of str
        Which of the model's expressions to compile (one shared function, shared
        subexpressions).
    cse : bool, keyword-only
        Common-subexpression elimination in the generated code.

    Returns
    -------
    NumpyEvaluator
    """
    if not isinstance(model, Model):
        raise ArgumentError(f"model: must be a Model, got {type(model).__name__}")
    values = model_values(model, names)
    flat, shapes, keys = [], {}, {}
    for n, v in values.items():
        f, shape, k = flatten(v)
        flat += f
        shapes[n] = shape
        if k is not None:
            keys[n] = k
    params = _free_check(model, flat)
    flat = [_inline_units(e) for e in flat]
    args = [*model.q, *model.x, *(getattr(model, p) for p in params)]
    printer = _Printer({"fully_qualified_modules": False, "inline": True,
                        "allow_unknown_functions": True,
                        "user_functions": {k: k for k in NUMPY_UNITS}})
    fn = sp.lambdify(args, flat, modules=[NUMPY_UNITS, "numpy"], cse=cse, printer=printer,
                     docstring_limit=0)
    return NumpyEvaluator(names=tuple(values), shapes=shapes, keys=keys, parameters=params,
                          n_robots=model.N, source=inspect.getsource(fn), _fn=fn)


def mpmath_function(args: Sequence[sp.Symbol], exprs, *, extra: dict | None = None):
    """``lambdify`` ``exprs`` to mpmath with CSE (call it under ``mpmath.workdps(...)``).

    Used for the 50-digit identity checks and the tests' references; ``extra`` adds module
    functions for custom SymPy functions.
    """
    return sp.lambdify(list(args), exprs, modules=[{**MPMATH_UNITS, **(extra or {})}, "mpmath"],
                       cse=True, docstring_limit=0)
