"""SymPy -> vectorized interval code (the bound engine's evaluators).

:func:`interval_lambdify` turns SymPy expressions into a Python function over
:class:`~canav_verify.intervals.arith.Interval` arrays, like ``sympy.lambdify`` but every node is
enclosed soundly. The generated source is kept (``.source``) and uses common-subexpression
elimination. The translation is a SymPy :class:`~sympy.printing.codeprinter.CodePrinter`
subclass (one ``_print_<Class>`` method per node; the checker has its own, ``arb_code``).
Supported nodes:

* Symbol; Integer (a float literal when it is a double); Rational and Float (enclosed with
  :func:`~canav_verify.intervals.arith.const`, hoisted out of the body as explicit end points);
* Add; Mul (a coefficient -1 as negation; factors with negative exponents as one division);
* Pow with an integer exponent (``sqr`` for 2) or an exponent ``p / 2**k`` (``k`` square
  roots, then the integer power ``p``: 1/2, -1/2, 3/2, -3/2, ...; SymPy folds nested roots such
  as ``sqrt(Abs(x))**3`` into ``Abs(x)**(3/4)``);
* Abs, sign, Max, Min, Heaviside, Piecewise, and the model's ``UnitX``/``UnitY``;
* exp, log, erfc, ``pi``, ``E`` and a Pow with any other exponent as ``exp(exponent * log(base))``
  (:mod:`canav_verify.intervals.elementary`; eq 51's SNR), and DiracDelta (0 away from 0,
  unbounded on boxes reaching 0: the derivative of a kink);
* in conditions: relationals (< <= > >= == !=), And, Or, Not, True, False.

Anything else raises ``NotImplementedError`` naming the SymPy class.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from sympy.printing.codeprinter import CodePrinter

from canav_verify.errors import ArgumentError
from canav_verify.intervals import _codegen
from canav_verify.intervals.arith import (
    Interval,
    _make,
    as_interval,
    eq,
    ge,
    gt,
    iabs,
    imax,
    imin,
    le,
    lt,
    ne,
    pow_int,
    sqr,
    sqrt,
)
from canav_verify.intervals.constants import double_enclosure, exact_values
from canav_verify.intervals.elementary import PI, erfc, exp, log, pow_const
from canav_verify.intervals.special import (
    dirac_delta,
    heaviside,
    piecewise,
    sign,
    unit_x,
    unit_y,
)
from canav_verify.intervals.truth import Truth

__all__ = ["IntervalFunction", "TruthFunction", "interval_lambdify", "truth_lambdify"]

_RELATIONS = {
    sp.StrictLessThan: "_lt",
    sp.LessThan: "_le",
    sp.StrictGreaterThan: "_gt",
    sp.GreaterThan: "_ge",
    sp.Equality: "_eq",
    sp.Unequality: "_ne",
}

_NAMESPACE = {
    "_iv": Interval,
    "_sqr": sqr,
    "_sqrt": sqrt,
    "_pow": pow_int,
    "_abs": iabs,
    "_max": imax,
    "_min": imin,
    "_heaviside": heaviside,
    "_sign": sign,
    "_piecewise": piecewise,
    "_unit_x": unit_x,
    "_unit_y": unit_y,
    "_lt": lt,
    "_le": le,
    "_gt": gt,
    "_ge": ge,
    "_eq": eq,
    "_ne": ne,
    "_TRUE": Truth.constant(True),
    "_FALSE": Truth.constant(False),
    "_exp": exp,
    "_dirac": dirac_delta,
    "_log": log,
    "_erfc": erfc,
    "_powc": pow_const,
}


class _IntervalPrinter(CodePrinter):
    """SymPy node -> Python source over Intervals (:meth:`expr`) or Truths (:meth:`cond`).

    A :class:`~sympy.printing.codeprinter.CodePrinter`: one ``_print_<Class>`` method per
    supported node; every other printing method of SymPy's printers raises (names the class).
    A node printed where the other kind is expected (a condition as a number, or a number as a
    condition) is unsupported as well.
    """

    printmethod = "_canav_interval_code"
    language = "Python"
    _default_settings = {**CodePrinter._default_settings, "strict": True}

    def __init__(self, names: dict, boolean_temps: frozenset):
        super().__init__()
        self.names = names
        self.boolean_temps = boolean_temps
        self.constants: dict[tuple[float, float], str] = {}
        self.header: list[str] = []
        self._condition = False  # printing a condition (Truth) rather than a number

    # -- entry points -----------------------------------------------------------------------
    def expr(self, e) -> str:
        """Source of an Interval-valued expression."""
        return self._in_context(e, False)

    def cond(self, c) -> str:
        """Source of a Truth-valued condition."""
        return self._in_context(c, True)

    def _in_context(self, e, condition: bool) -> str:
        outer, self._condition = self._condition, condition
        try:
            return self._print(e)
        finally:
            self._condition = outer

    def _print(self, e, **kwargs):
        if not isinstance(e, sp.Symbol) and _codegen.is_condition(e) != self._condition:
            raise _codegen.unsupported(e)
        return super()._print(e, **kwargs)

    # -- what CodePrinter asks of a language ---------------------------------------------------
    def _get_statement(self, codestring):
        return codestring

    def _get_comment(self, text):
        return f"# {text}"

    def _declare_number_const(self, name, value):
        return f"{name} = {value}"

    def _format_code(self, lines):
        return lines

    def _traverse_matrix_indices(self, mat):  # pragma: no cover - matrices are not printed
        raise NotImplementedError("matrices")

    def _get_loop_opening_ending(self, indices):  # pragma: no cover
        raise NotImplementedError("loops")

    def _unsupported(self, e, *args, **kwargs):
        raise _codegen.unsupported(e)

    emptyPrinter = _unsupported

    # -- atoms ------------------------------------------------------------------------------
    def _print_Symbol(self, e):
        if self._condition:
            if e in self.boolean_temps:
                return self.names[e]
            raise _codegen.unsupported(e)
        if e in self.boolean_temps:
            raise ArgumentError(f"exprs: condition {e} used as a number")
        return self.names[e]

    _print_Dummy = _print_Symbol

    def number(self, e) -> str:
        """A Rational or Float: a double literal when exact, else hoisted end points."""
        if not isinstance(e, sp.Rational | sp.Float):
            raise _codegen.unsupported(e)
        ends = [double_enclosure(q) for q in exact_values(e, name="constant")]
        lo, hi = min(x[0] for x in ends), max(x[1] for x in ends)
        if lo == hi:
            text = repr(lo)
            return f"({text})" if lo < 0 else text
        key = (lo, hi)
        if key not in self.constants:
            self.constants[key] = name = f"_k{len(self.constants)}"
            self.header.append(f"{name} = _iv({lo!r}, {hi!r})  # {e}")
        return self.constants[key]

    def _print_Number(self, e):
        return self.number(e)

    _print_Integer = _print_Rational = _print_Float = _print_Zero = _print_One = _print_Number
    _print_NegativeOne = _print_Half = _print_Number

    def interval_constant(self, ends, label) -> str:
        key = (float(ends[0]), float(ends[1]))
        if key not in self.constants:
            self.constants[key] = name = f"_k{len(self.constants)}"
            self.header.append(f"{name} = _iv({key[0]!r}, {key[1]!r})  # {label}")
        return self.constants[key]

    def _print_Pi(self, e):
        return self.interval_constant(PI, "pi")

    def _print_Exp1(self, e):
        return "_exp(1.0)"

    # -- arithmetic -------------------------------------------------------------------------
    def _print_Add(self, e, order=None):
        parts = []
        for k, term in enumerate(_codegen.ordered_terms(e)):
            coeff, _ = term.as_coeff_Mul()
            if k and coeff.is_negative:
                parts.append(f" - {self._print(-term)}")
            else:
                parts.append((" + " if k else "") + self._print(term))
        return f"({''.join(parts)})"

    def _print_Mul(self, e):
        coeff, rest = e.as_coeff_Mul()
        num, den = [], []
        for f in sp.Mul.make_args(rest):
            if isinstance(f, sp.Pow) and f.exp.is_Rational and f.exp.is_negative:
                den.append(self._print(sp.Pow(f.base, -f.exp)))
            else:
                num.append(self._print(f))
        negate = coeff == -1
        if coeff not in (1, -1):
            num.insert(0, self.number(coeff))
        text = " * ".join(num) if num else "1.0"
        if den:
            divisor = den[0] if len(den) == 1 else f"({' * '.join(den)})"
            text = f"{text} / {divisor}"
        return f"(-({text}))" if negate else f"({text})"

    def _print_Pow(self, e, rational=False):
        base, exp = e.args
        if exp.is_Integer:
            n = int(exp)
            b = self._print(base)
            power = f"_sqr({b})" if abs(n) == 2 else f"_pow({b}, {abs(n)})" if abs(n) != 1 else b
            return f"(1.0 / {power})" if n < 0 else power
        q = int(exp.q) if exp.is_Rational else 0
        if q > 1 and q & (q - 1) == 0:  # p / 2**k: k square roots, then the integer power p
            p = int(exp.p)
            root = self._print(base)
            for _ in range(q.bit_length() - 1):
                root = f"_sqrt({root})"
            power = root if abs(p) == 1 else f"_pow({root}, {abs(p)})"
            return f"(1.0 / {power})" if p < 0 else power
        # any other exponent (issue 17: eq 51's 10**(433/1000), d**(193/50) after CSE):
        # exp(exponent * log(base)); log's conventions where the base reaches <= 0
        if base is sp.E:
            return f"_exp({self._print(exp)})"
        return f"_powc({self._print(base)}, {self._print(exp)})"

    def _print_Abs(self, e):
        return f"_abs({self._print(e.args[0])})"

    def _fold(self, fn, args):
        out = self._print(args[-1])
        for a in reversed(args[:-1]):
            out = f"{fn}({self._print(a)}, {out})"
        return out

    def _print_Max(self, e):
        return self._fold("_max", e.args)

    def _print_Min(self, e):
        return self._fold("_min", e.args)

    def _print_Heaviside(self, e):
        x, h0 = (e.args + (sp.S.Half,))[:2]
        return f"_heaviside({self._print(x)}, {self._print(h0)})"

    def _print_sign(self, e):
        return f"_sign({self._print(e.args[0])})"

    def _print_Piecewise(self, e):
        pairs = ", ".join(f"({self.expr(v)}, {self.cond(c)})" for v, c in e.args)
        return f"_piecewise({pairs})"

    def _print_UnitX(self, e):
        return f"_unit_x({self._print(e.args[0])}, {self._print(e.args[1])})"

    def _print_UnitY(self, e):
        return f"_unit_y({self._print(e.args[0])}, {self._print(e.args[1])})"

    def _print_elementary(self, e):  # elementary.py
        if len(e.args) != 1:
            raise _codegen.unsupported(e)
        return f"_{type(e).__name__}({self._print(e.args[0])})"

    _print_exp = _print_log = _print_erfc = _print_elementary

    def _print_DiracDelta(self, e):  # from differentiating a kink (eq 51's SNR)
        k = int(e.args[1]) if len(e.args) > 1 else 0
        return f"_dirac({self._print(e.args[0])}, {k})"

    # -- conditions -------------------------------------------------------------------------
    def _print_BooleanTrue(self, c):
        return "_TRUE"

    def _print_BooleanFalse(self, c):
        return "_FALSE"

    def _print_Relational(self, c):
        fn = _RELATIONS.get(type(c))
        if fn is None:
            raise _codegen.unsupported(c)
        return f"{fn}({self.expr(c.lhs)}, {self.expr(c.rhs)})"

    def _print_And(self, c):
        return f"({' & '.join(self._print(a) for a in c.args)})"

    def _print_Or(self, c):
        return f"({' | '.join(self._print(a) for a in c.args)})"

    def _print_Not(self, c):
        return f"(~{self._print(c.args[0])})"

    def _print_BooleanFunction(self, c):
        """ITE, Xor, Implies, Equivalent: rewritten with And/Or/Not."""
        rewritten = _codegen.rewrite_connective(c)
        if rewritten is None:
            raise _codegen.unsupported(c)
        return self._print(rewritten)

    _print_ITE = _print_Xor = _print_Implies = _print_Equivalent = _print_BooleanFunction


# Every printing method inherited from SymPy's printers that is not defined above prints some
# other node (Function, Infinity, NaN, Integral, ...): none of them can be enclosed.
for _name in dir(CodePrinter):
    if _name.startswith("_print_") and _name not in _IntervalPrinter.__dict__:
        setattr(_IntervalPrinter, _name, _IntervalPrinter._unsupported)
del _name


def _generate(args, exprs, *, cse, name, boolean):
    what = "conditions" if boolean else "exprs"
    name = _codegen.check_name(name)
    prep = _codegen.prepare(args, exprs, cse=cse, boolean=boolean, what=what)
    tr = _IntervalPrinter(prep.names, prep.boolean_temps)
    body = []
    for sym, value in prep.replacements:
        text = tr.cond(value) if sym in prep.boolean_temps else tr.expr(value)
        body.append(f"{prep.names[sym]} = {text}")
    returns = [tr.cond(r) if boolean else tr.expr(r) for r in prep.reduced]
    params = [prep.names[a] for a in prep.args]
    title = "interval conditions" if boolean else "interval enclosure"
    source = _codegen.assemble(name, params, tr.header, body, returns, title=title)
    func = _codegen.compile_function(source, name, dict(_NAMESPACE), tag="interval")
    return prep, source, func


def _inputs(args, values) -> list[Interval]:
    if len(values) != len(args):
        raise ArgumentError(
            f"intervals: expected {len(args)} values (one per symbol), got {len(values)}"
        )
    out = []
    for k, v in enumerate(values):
        try:
            out.append(as_interval(v))
        except ArgumentError as exc:
            raise ArgumentError(f"intervals[{k}] ({args[k]}): {exc}") from exc
    return out


CHUNK = 1 << 16
"""Boxes per evaluation chunk: large batches are evaluated in cache-sized pieces (about 2x
faster at 10**6 boxes than one pass over whole arrays, which is bound by page faults)."""


def _evaluate(func, ins: list[Interval]) -> list:
    """Run a generated function on the inputs broadcast to one shape, in chunks of
    :data:`CHUNK` boxes; every output (Interval or Truth) comes back in that shape."""
    shape = np.broadcast_shapes(*(v.shape for v in ins))
    size = int(np.prod(shape, dtype=np.int64))
    if size <= CHUNK:
        return [_broadcast(out, shape) for out in func(*ins)]
    flat = [
        (np.broadcast_to(v.lo, shape).reshape(-1), np.broadcast_to(v.hi, shape).reshape(-1))
        for v in ins
    ]
    pieces = []
    for start in range(0, size, CHUNK):
        stop = min(start + CHUNK, size)
        chunk = [_make(lo[start:stop], hi[start:stop]) for lo, hi in flat]
        pieces.append([_broadcast(out, (stop - start,)) for out in func(*chunk)])
    return [_concat([p[k] for p in pieces], shape) for k in range(len(pieces[0]))]


def _broadcast(out, shape):
    if isinstance(out, Truth):
        return Truth(np.broadcast_to(out.yes, shape), np.broadcast_to(out.no, shape))
    out = as_interval(out)
    if out.shape == shape:
        return out
    return _make(np.broadcast_to(out.lo, shape), np.broadcast_to(out.hi, shape))


def _concat(chunks, shape):
    if isinstance(chunks[0], Truth):
        yes = np.concatenate([c.yes for c in chunks]).reshape(shape)
        return Truth(yes, np.concatenate([c.no for c in chunks]).reshape(shape))
    lo = np.concatenate([c.lo for c in chunks]).reshape(shape)
    return _make(lo, np.concatenate([c.hi for c in chunks]).reshape(shape))


@dataclass(frozen=True, eq=False)
class IntervalFunction:
    """A compiled interval enclosure of SymPy expressions.

    Attributes
    ----------
    args : tuple of Symbol
        Parameters, in call order.
    exprs : tuple of Expr
        The enclosed expressions, in output order.
    source : str
        The generated Python source.
    name : str
        Name of the generated function.
    """

    args: tuple
    exprs: tuple
    source: str
    name: str
    _func: Callable = field(repr=False)

    def __call__(self, *intervals) -> tuple[Interval, ...]:
        """Enclose every expression over the given boxes.

        Parameters
        ----------
        *intervals : Interval or float or array_like of float
            One per symbol in ``args``; numbers and float arrays are exact points. Shapes
            broadcast (one interval per box).

        Returns
        -------
        tuple of Interval
            One per expression, each of the broadcast shape of the inputs; every value of the
            expression at a point of the box lies in it.
        """
        return tuple(_evaluate(self._func, _inputs(self.args, intervals)))


@dataclass(frozen=True, eq=False)
class TruthFunction:
    """A compiled three-valued evaluation of SymPy conditions over interval boxes.

    Attributes
    ----------
    args : tuple of Symbol
    conditions : tuple of Boolean
    source : str
    name : str
    """

    args: tuple
    conditions: tuple
    source: str
    name: str
    _func: Callable = field(repr=False)

    def __call__(self, *intervals) -> tuple[Truth, ...]:
        """Decide every condition over the given boxes.

        Returns
        -------
        tuple of Truth
            One per condition, of the broadcast shape of the inputs: ``yes`` where the condition
            holds at every point of the box, ``no`` where it holds at none.
        """
        return tuple(_evaluate(self._func, _inputs(self.args, intervals)))


def interval_lambdify(args, exprs, *, cse: bool = True, name: str = "f") -> IntervalFunction:
    """Compile SymPy expressions to a vectorized sound interval evaluator.

    Parameters
    ----------
    args : Symbol or sequence of Symbol
        Parameters of the generated function, in order.
    exprs : Expr or sequence of Expr
        Expressions to enclose (free symbols must be in ``args``).
    cse : bool, optional
        Share common subexpressions (``sympy.cse``). Default True.
    name : str, optional
        Name of the generated function (appears in ``.source`` and tracebacks).

    Returns
    -------
    IntervalFunction
        Call it with one Interval (or float) per symbol; it returns one Interval per expression.

    Raises
    ------
    ArgumentError
        Bad ``args``/``exprs``/``name``.
    NotImplementedError
        A node that cannot be enclosed (names its SymPy class).

    Examples
    --------
    >>> import sympy as sp
    >>> from canav_verify.intervals import Interval, interval_lambdify
    >>> x = sp.Symbol("x")
    >>> f = interval_lambdify([x], [x**2 - x])
    >>> f(Interval(0.0, 1.0))[0].lo <= -0.25
    array(True)
    """
    prep, source, func = _generate(args, exprs, cse=cse, name=name, boolean=False)
    return IntervalFunction(prep.args, prep.exprs, source, name, func)


def truth_lambdify(args, conditions, *, cse: bool = True, name: str = "g") -> TruthFunction:
    """Compile SymPy conditions to a vectorized three-valued evaluator over boxes.

    Parameters
    ----------
    args : Symbol or sequence of Symbol
        Parameters, in order.
    conditions : Boolean or sequence of Boolean
        Relationals (``<``, ``<=``, ``>``, ``>=``, ``Eq``, ``Ne``) combined with And, Or, Not;
        True/False. Both sides of a relational may use every expression node of
        :func:`interval_lambdify`.
    cse : bool, optional
        Share common subexpressions. Default True.
    name : str, optional
        Name of the generated function.

    Returns
    -------
    TruthFunction
        Call it with one Interval (or float) per symbol; it returns one
        :class:`~canav_verify.intervals.truth.Truth` per condition.
    """
    prep, source, func = _generate(args, conditions, cse=cse, name=name, boolean=True)
    return TruthFunction(prep.args, prep.exprs, source, name, func)
