"""SymPy -> python-flint ``arb`` code (the independent checker's arithmetic).

Same node set as :mod:`canav_verify.intervals.printer`, translated independently in arb ball
semantics (a different arithmetic from the float intervals, on the same SymPy model):

* integers are exact Python ints; rationals ``arb(p) / q`` and Floats (the union of the exact
  values of :func:`~canav_verify.intervals.constants.exact_values`) are computed at the start of
  every call, so they follow the working precision ``flint.ctx.prec`` (53 bits by default);
* integer powers are taken at the two exact ends of the monotone piece (``abs_lower/abs_upper``
  for even powers, ``lower/upper`` for odd ones): ``arb ** 2`` is NaN on balls containing 0 and
  ``x * x`` of a ball is not even non-negative; ``sqrt`` is taken after ``nonnegative_part()``;
* Max/Min are arb's own ``max``/``min``; Heaviside, Piecewise and ``UnitX``/``UnitY`` are enclosed
  with ``arb.union`` as in the interval printer;
* exp, log, erfc, ``pi`` and a Pow with a symbolic exponent (``exp(exponent * log(base))``) are
  arb's own functions (:mod:`canav_verify.intervals.arb_elementary`; eq 51's SNR).

A NaN ball means "unknown" (the whole line): division by a ball containing 0, ``sqrt`` of a
ball entirely below 0, a Piecewise with no branch that can be taken.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from flint import arb, ctx

from canav_verify.errors import ArgumentError
from canav_verify.intervals import _codegen
from canav_verify.intervals.arb_elementary import BALL, INTERVAL
from canav_verify.intervals.arb_interval import _FALSE, _TRUE, ArbInterval, ArbTruth, namespace
from canav_verify.intervals.constants import exact_values
from canav_verify.symbolic.functions import UnitX, UnitY

__all__ = [
    "ArbFunction",
    "ArbTruth",
    "ArbTruthFunction",
    "arb_lambdify",
    "arb_truth_lambdify",
    "box_to_arb",
]


# -- runtime helpers (the generated code's namespace) ------------------------------------------
_UNIT = arb(0, 1)  # [-1, 1], exact


def _ball(value) -> arb:
    return value if isinstance(value, arb) else arb(value)


def _rat(p: int, q: int) -> arb:
    return arb(p) / q


def _sqr(x: arb) -> arb:
    # t -> t*t is increasing in |t|: square the exact ends abs_lower/abs_upper (point balls, so
    # no NaN from ** and no dependency effect: a ball times itself is not even non-negative).
    x = _ball(x)
    lo, hi = x.abs_lower(), x.abs_upper()
    return (lo * lo).union(hi * hi)


def _sqrt(x: arb) -> arb:
    x = _ball(x)
    if x < 0:
        return arb.nan()  # no real square root anywhere on the ball
    return x.nonnegative_part().sqrt()


def _pow(x: arb, n: int) -> arb:
    """``x**n`` for an integer ``n >= 2`` from the ends of the monotone piece."""
    x = _ball(x)
    if n % 2 == 0:
        return (x.abs_lower() ** n).union(x.abs_upper() ** n)
    return (x.lower() ** n).union(x.upper() ** n)


def _max(a, b) -> arb:
    return _ball(a).max(_ball(b))


def _min(a, b) -> arb:
    return _ball(a).min(_ball(b))


def _heaviside(x, h0) -> arb:
    x = _ball(x)
    if x > 0:
        return arb(1)
    if x < 0:
        return arb(0)
    return arb(0).union(arb(1)).union(_ball(h0))


def _sign(x) -> arb:
    x = _ball(x)
    if x > 0:
        return arb(1)
    if x < 0:
        return arb(-1)
    if x.is_zero():
        return arb(0)
    if x.is_finite() and x.lower() >= 0:
        return arb(0.5, 0.5)  # [0, 1]
    if x.is_finite() and x.upper() <= 0:
        return arb(-0.5, 0.5)  # [-1, 0]
    return _UNIT


def _piecewise(*pairs) -> arb:
    result = None
    for value, cond in pairs:
        if cond.no:
            continue
        value = _ball(value)
        result = value if result is None else result.union(value)
        if cond.yes:
            break  # later branches cannot be taken
    return arb.nan() if result is None else result


def _unit(component, ax, ay) -> arb:
    c = _ball(component)
    if c.is_zero():
        return arb(0)  # 0 on the box (and 0 at the origin)
    natural = c / _sqrt(_sqr(_ball(ax)) + _sqr(_ball(ay)))
    if not natural.is_finite():  # the box touches the origin: the component's sign bounds it
        if c.is_finite() and c.lower() >= 0:
            return arb(0.5, 0.5)  # [0, 1]
        if c.is_finite() and c.upper() <= 0:
            return arb(-0.5, 0.5)  # [-1, 0]
        return _UNIT
    if not natural.overlaps(_UNIT):
        return _UNIT
    return natural.intersection(_UNIT)


def _unit_x(ax, ay) -> arb:
    return _unit(ax, ax, ay)


def _unit_y(ax, ay) -> arb:
    return _unit(ay, ax, ay)


def _lt(a, b) -> ArbTruth:
    a, b = _ball(a), _ball(b)
    return ArbTruth(a < b, a >= b)  # on overlapping balls both are False


def _le(a, b) -> ArbTruth:
    a, b = _ball(a), _ball(b)
    return ArbTruth(a <= b, a > b)


def _gt(a, b) -> ArbTruth:
    return _lt(b, a)


def _ge(a, b) -> ArbTruth:
    return _le(b, a)


def _eq(a, b) -> ArbTruth:
    a, b = _ball(a), _ball(b)
    return ArbTruth(a == b, a != b)


def _ne(a, b) -> ArbTruth:
    return ~_eq(a, b)


_NAMESPACE = {
    "_arb": arb,
    "_rat": _rat,
    "_sqr": _sqr,
    "_sqrt": _sqrt,
    "_pow": _pow,
    "_max": _max,
    "_min": _min,
    "_heaviside": _heaviside,
    "_sign": _sign,
    "_piecewise": _piecewise,
    "_unit_x": _unit_x,
    "_unit_y": _unit_y,
    "_lt": _lt,
    "_le": _le,
    "_gt": _gt,
    "_ge": _ge,
    "_eq": _eq,
    "_ne": _ne,
    "_TRUE": _TRUE,
    "_FALSE": _FALSE,
}

_RELATIONS = {
    sp.StrictLessThan: "_lt",
    sp.LessThan: "_le",
    sp.StrictGreaterThan: "_gt",
    sp.GreaterThan: "_ge",
    sp.Equality: "_eq",
    sp.Unequality: "_ne",
}


# -- translation -------------------------------------------------------------------------------
class _ArbTranslator:
    """SymPy node -> Python source over arb balls (``expr``) or ArbTruths (``cond``)."""

    def __init__(self, names: dict, boolean_temps: frozenset):
        self.names = names
        self.boolean_temps = boolean_temps
        self.constants: dict[tuple, str] = {}
        self.prologue: list[str] = []

    def number(self, e) -> str:
        if isinstance(e, sp.Integer):
            return f"({int(e)})" if e < 0 else str(int(e))
        if not isinstance(e, sp.Rational | sp.Float):
            raise _codegen.unsupported(e)
        values = exact_values(e, name="constant")
        if key := self.constants.get(values):
            return key
        parts = [f"_rat({q.numerator}, {q.denominator})" for q in values]
        text = parts[0] + "".join(f".union({p})" for p in parts[1:])
        self.constants[values] = name = f"_k{len(self.constants)}"
        self.prologue.append(f"{name} = {text}  # {e}")
        return name

    def expr(self, e) -> str:
        if isinstance(e, sp.Symbol):
            if e in self.boolean_temps:
                raise ArgumentError(f"exprs: condition {e} used as a number")
            return self.names[e]
        if isinstance(e, sp.Number):
            return self.number(e)
        if isinstance(e, sp.Add):
            terms = []
            for k, t in enumerate(_codegen.ordered_terms(e)):
                if k and t.as_coeff_Mul()[0].is_negative:
                    terms.append(f" - {self.expr(-t)}")
                else:
                    terms.append((" + " if k else "") + self.expr(t))
            return f"({''.join(terms)})"
        if isinstance(e, sp.Mul):
            return self.mul(e)
        if isinstance(e, sp.Pow):
            return self.pow(e)
        if isinstance(e, sp.Abs):
            return f"abs(_arb({self.expr(e.args[0])}))"
        if isinstance(e, sp.Max | sp.Min):
            fn = "_max" if isinstance(e, sp.Max) else "_min"
            out = self.expr(e.args[-1])
            for a in reversed(e.args[:-1]):
                out = f"{fn}({self.expr(a)}, {out})"
            return out
        if isinstance(e, sp.Heaviside):
            x, h0 = (e.args + (sp.S.Half,))[:2]
            return f"_heaviside({self.expr(x)}, {self.expr(h0)})"
        if isinstance(e, sp.sign):
            return f"_sign({self.expr(e.args[0])})"
        if isinstance(e, sp.Piecewise):
            pairs = ", ".join(f"({self.expr(v)}, {self.cond(c)})" for v, c in e.args)
            return f"_piecewise({pairs})"
        if isinstance(e, UnitX | UnitY):
            fn = "_unit_x" if isinstance(e, UnitX) else "_unit_y"
            return f"{fn}({self.expr(e.args[0])}, {self.expr(e.args[1])})"
        if isinstance(e, sp.exp | sp.log | sp.erfc) and len(e.args) == 1:  # arb_elementary
            return f"_{type(e).__name__}({self.expr(e.args[0])})"
        if isinstance(e, sp.DiracDelta):  # from differentiating a kink: see arb_elementary
            k = int(e.args[1]) if len(e.args) > 1 else 0
            return f"_dirac({self.expr(e.args[0])}, {k})"
        if e is sp.pi or e is sp.E:
            return "_pi()" if e is sp.pi else "_exp(1)"
        raise _codegen.unsupported(e)

    def mul(self, e) -> str:
        coeff, rest = e.as_coeff_Mul()
        num, den = [], []
        for f in sp.Mul.make_args(rest):
            if isinstance(f, sp.Pow) and f.exp.is_Rational and f.exp.is_negative:
                den.append(self.expr(sp.Pow(f.base, -f.exp)))
            else:
                num.append(self.expr(f))
        if coeff not in (1, -1):
            num.insert(0, self.number(coeff))
        text = " * ".join(num) if num else "_arb(1)"
        if den:
            text = f"{text} / {den[0] if len(den) == 1 else '(' + ' * '.join(den) + ')'}"
        return f"(-({text}))" if coeff == -1 else f"({text})"

    def pow(self, e) -> str:
        base, exp = e.args
        q = int(exp.q) if exp.is_Rational else 0
        if q >= 1 and q & (q - 1) == 0:  # p / 2**k (k = 0 for integers)
            n = int(exp.p)
            b = self.expr(base)
            for _ in range(q.bit_length() - 1):
                b = f"_sqrt({b})"
            m = abs(n)
            power = b if m == 1 else f"_sqr({b})" if m == 2 else f"_pow({b}, {m})"
            return f"(1 / {power})" if n < 0 else power
        if not exp.is_Rational:  # a symbolic exponent: exp(exponent * log(base))
            return f"_powc({self.expr(base)}, {self.expr(exp)})"
        raise NotImplementedError(
            f"cannot enclose SymPy Pow with exponent {exp} (integer or p/2**k only): {e}"
        )

    def cond(self, c) -> str:
        if c is sp.true:
            return "_TRUE"
        if c is sp.false:
            return "_FALSE"
        if isinstance(c, sp.Symbol) and c in self.boolean_temps:
            return self.names[c]
        fn = _RELATIONS.get(type(c))
        if fn is not None:
            return f"{fn}({self.expr(c.lhs)}, {self.expr(c.rhs)})"
        if isinstance(c, sp.And | sp.Or):
            op = " & " if isinstance(c, sp.And) else " | "
            return f"({op.join(self.cond(a) for a in c.args)})"
        if isinstance(c, sp.Not):
            return f"(~{self.cond(c.args[0])})"
        rewritten = _codegen.rewrite_connective(c)
        if rewritten is not None:
            return self.cond(rewritten)
        raise _codegen.unsupported(c)


def _namespace(arithmetic: str) -> dict:
    if arithmetic == "ball":
        return {**_NAMESPACE, **BALL}
    if arithmetic == "interval":
        return {**namespace(), **INTERVAL}
    raise ArgumentError(f"arithmetic: must be 'ball' or 'interval', got {arithmetic!r}")


def _generate(args, exprs, *, cse, name, boolean, arithmetic="ball"):
    what = "conditions" if boolean else "exprs"
    name = _codegen.check_name(name)
    prep = _codegen.prepare(args, exprs, cse=cse, boolean=boolean, what=what)
    tr = _ArbTranslator(prep.names, prep.boolean_temps)
    body = []
    for sym, value in prep.replacements:
        text = tr.cond(value) if sym in prep.boolean_temps else tr.expr(value)
        body.append(f"{prep.names[sym]} = {text}")
    returns = [tr.cond(r) if boolean else f"_arb({tr.expr(r)})" for r in prep.reduced]
    params = [prep.names[a] for a in prep.args]
    title = "arb conditions" if boolean else "arb enclosure"
    source = _codegen.assemble(name, params, [], tr.prologue + body, returns, title=title)
    func = _codegen.compile_function(source, name, _namespace(arithmetic), tag="arb")
    return prep, source, func


def _check_prec(prec):
    if prec is None:
        return None
    if not isinstance(prec, numbers.Integral) or isinstance(prec, bool) or prec < 2:
        raise ArgumentError(f"prec: must be an integer >= 2 (bits), got {prec!r}")
    return int(prec)


def _balls(args, values) -> list[arb]:
    if len(values) != len(args):
        raise ArgumentError(f"arbs: expected {len(args)} balls (one per symbol), got {len(values)}")
    out = []
    for k, v in enumerate(values):
        if isinstance(v, arb | ArbInterval):
            out.append(v)
        elif isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_):
            out.append(arb(float(v)) if isinstance(v, float | np.floating) else arb(int(v)))
        else:
            raise ArgumentError(
                f"arbs[{k}] ({args[k]}): expected an arb or a number, got {type(v).__name__}"
            )
    return out


def _run(func, args, values, prec):
    balls = _balls(args, values)
    prec = _check_prec(prec)
    if prec is None:
        return func(*balls)
    old = ctx.prec
    ctx.prec = prec
    try:
        return func(*balls)
    finally:
        ctx.prec = old


@dataclass(frozen=True, eq=False)
class ArbFunction:
    """A compiled arb-ball enclosure of SymPy expressions.

    Attributes
    ----------
    args : tuple of Symbol
    exprs : tuple of Expr
    source : str
        The generated Python source.
    name : str
    """

    args: tuple
    exprs: tuple
    source: str
    name: str
    _func: Callable = field(repr=False)

    def __call__(self, *arbs, prec: int | None = None) -> tuple[arb, ...]:
        """Enclose every expression over the given balls.

        Parameters
        ----------
        *arbs : flint.arb or int or float
            One per symbol (numbers are exact balls); see :func:`box_to_arb` for boxes.
        prec : int, optional
            Working precision in bits for this call; default: the current ``flint.ctx.prec``.

        Returns
        -------
        tuple of flint.arb
            One ball per expression; NaN means unknown (the whole line).
        """
        return _run(self._func, self.args, arbs, prec)


@dataclass(frozen=True, eq=False)
class ArbTruthFunction:
    """A compiled three-valued evaluation of SymPy conditions on arb balls."""

    args: tuple
    conditions: tuple
    source: str
    name: str
    _func: Callable = field(repr=False)

    def __call__(self, *arbs, prec: int | None = None) -> tuple[ArbTruth, ...]:
        """Decide every condition on the given balls (one :class:`ArbTruth` per condition)."""
        return _run(self._func, self.args, arbs, prec)


def arb_lambdify(args, exprs, *, cse: bool = True, name: str = "f",
                 arithmetic: str = "ball") -> ArbFunction:
    """Compile SymPy expressions to an arb-ball evaluator (one ball per argument per call).

    Parameters
    ----------
    args : Symbol or sequence of Symbol
        Parameters, in order.
    exprs : Expr or sequence of Expr
        Expressions to enclose.
    cse : bool, optional
        Share common subexpressions. Default True.
    name : str, optional
        Name of the generated function.
    arithmetic : {"ball", "interval"}, optional
        ``"ball"``: arb balls (default). ``"interval"``: :class:`~canav_verify.intervals.
        arb_interval.ArbInterval` values, intervals whose ends are exact arb numbers (the
        replay's arithmetic: ball radii have 30 bits and cannot keep wide non-negative ranges
        non-negative).

    Returns
    -------
    ArbFunction

    Raises
    ------
    ArgumentError
        Bad ``args``/``exprs``/``name``.
    NotImplementedError
        A node that cannot be enclosed (names its SymPy class).
    """
    prep, source, func = _generate(args, exprs, cse=cse, name=name, boolean=False,
                                   arithmetic=arithmetic)
    return ArbFunction(prep.args, prep.exprs, source, name, func)


def arb_truth_lambdify(args, conditions, *, cse: bool = True, name: str = "g",
                       arithmetic: str = "ball") -> ArbTruthFunction:
    """Compile SymPy conditions to a three-valued evaluator on arb balls.

    ``a < b`` is certainly true when arb says ``a < b`` and certainly false when arb says
    ``a >= b`` (python-flint answers False to both on overlapping balls).
    """
    prep, source, func = _generate(args, conditions, cse=cse, name=name, boolean=True,
                                   arithmetic=arithmetic)
    return ArbTruthFunction(prep.args, prep.exprs, source, name, func)


def box_to_arb(lo: float, hi: float) -> arb:
    """The arb ball containing the float interval ``[lo, hi]`` (both ends exactly).

    Parameters
    ----------
    lo, hi : float
        Ends, ``lo <= hi``; an infinite end gives the ball ``[+/- inf]``.

    Returns
    -------
    flint.arb
    """
    try:
        lo_f, hi_f = float(lo), float(hi)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"lo, hi: expected real numbers, got {lo!r}, {hi!r}") from exc
    if np.isnan(lo_f) or np.isnan(hi_f):
        raise ArgumentError(f"lo, hi: must not be NaN, got {lo!r}, {hi!r}")
    if lo_f > hi_f:
        raise ArgumentError(f"lo: must be <= hi, got lo={lo_f!r} > hi={hi_f!r}")
    return arb(lo_f).union(arb(hi_f))
