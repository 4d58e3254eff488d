"""SymPy -> arb code for the checker: a :class:`sympy.printing.codeprinter.CodePrinter`.

The checker's own printer, independent of the engine's interval printer and of
``canav_verify.intervals`` (tested: nothing under ``checker/`` imports them). One generated
source serves three arithmetics, chosen by the namespace it is compiled in: arb balls
(:mod:`.arb_balls`), intervals with exact arb end points (:mod:`.arb_endpoints`, tighter on
wide non-negative ranges) and the fast vectorised directed-rounding intervals
(:mod:`.directed_runtime`, a batch of boxes at once). Nodes: numbers (an integer exactly; a
rational as ``p / q``; a Float as the union of its binary value and of its decimal reading,
so either meaning is enclosed), ``+``, ``*``, integer and ``p/2**k`` powers, Abs, Max, Min,
Heaviside, sign, Piecewise, ``UnitX``, ``UnitY``, ``log``, ``erfc``, relations and And/Or/Not (ITE, Implies, Xor, Equivalent
rewritten). Anything else raises :class:`NotImplementedError` naming the SymPy class.
"""

from __future__ import annotations

import linecache
from dataclasses import dataclass
from itertools import count

import sympy as sp
from sympy.logic.boolalg import Boolean
from sympy.printing.codeprinter import CodePrinter

from canav_verify.checker import arb_balls, arb_endpoints, directed_runtime

__all__ = ["ArbCodePrinter", "ArbCode", "arb_code"]

_COUNTER = count()
_CACHE: dict = {}  # (args, exprs, name) -> ArbCode: a certificate asks for the same code often
_RELATIONS = {sp.StrictLessThan: "_lt", sp.LessThan: "_le", sp.StrictGreaterThan: "_gt",
              sp.GreaterThan: "_ge", sp.Equality: "_eq", sp.Unequality: "_ne"}


def _is_condition(e) -> bool:
    return isinstance(e, Boolean) and not isinstance(e, sp.Expr)


class ArbCodePrinter(CodePrinter):
    """Prints SymPy expressions and conditions as calls of the checker's arb runtime.

    Constants are hoisted into ``self.constants`` (name -> source) so that they are computed
    once per call at the caller's working precision.
    """

    printmethod = "_canav_arbcode"
    language = "Python"
    _default_settings = {**CodePrinter._default_settings, "strict": True}

    def __init__(self, names: dict, boolean_temps=frozenset()):
        super().__init__()
        self.names = names
        self.boolean_temps = frozenset(boolean_temps)
        self.constants: dict[str, str] = {}
        self._keys: dict[tuple, str] = {}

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

    def _unsupported(self, e):
        raise NotImplementedError(f"cannot enclose SymPy {type(e).__name__}: {e}")

    emptyPrinter = _unsupported
    _print_Basic = _unsupported
    _print_Function = _unsupported
    _print_not_supported = _unsupported

    # -- atoms ---------------------------------------------------------------------------------
    def _print_Symbol(self, e):
        if e not in self.names:
            raise NotImplementedError(f"free symbol {e} is not an argument")
        return self.names[e]

    def _constant(self, key, source, comment):
        if key not in self._keys:
            name = f"_k{len(self._keys)}"
            self._keys[key] = name
            self.constants[name] = f"{source}  # {comment}"
        return self._keys[key]

    def _print_Integer(self, e):
        return f"({int(e)})" if e < 0 else str(int(e))

    def _print_Rational(self, e):
        return self._constant(("q", e.p, e.q), f"_rat({e.p}, {e.q})", e)

    def _print_Float(self, e):
        q = sp.Rational(e)  # the binary value, exactly
        d = sp.Rational(str(e))  # the decimal it prints as
        parts = sorted({(int(q.p), int(q.q)), (int(d.p), int(d.q))})
        src = ".union(".join(f"_arb(_rat({p}, {r}))" for p, r in parts) + ")" * (len(parts) - 1)
        return self._constant(("f", *parts), src, e)

    def _print_NumberSymbol(self, e):
        self._unsupported(e)

    _print_ImaginaryUnit = _print_NumberSymbol

    def _print_Pi(self, e):  # issue 17: erfc's derivative (eq 51)
        return "_pi()"

    def _print_Exp1(self, e):
        return "_exp(_arb(1))"

    # -- arithmetic ----------------------------------------------------------------------------
    def _print_Add(self, e, order=None):
        terms = [self._print(t) for t in sp.Add.make_args(e)]
        return f"({' + '.join(terms)})"

    def _print_Mul(self, e):
        coeff, rest = e.as_coeff_Mul()
        num, den = [], []
        for f in sp.Mul.make_args(rest):
            if isinstance(f, sp.Pow) and f.exp.is_Rational and f.exp.is_negative:
                den.append(self._print(sp.Pow(f.base, -f.exp)))
            else:
                num.append(self._print(f))
        if coeff not in (1, -1):
            num.insert(0, self._print(coeff))
        text = " * ".join(num) if num else "_arb(1)"
        if den:
            text = f"{text} / ({' * '.join(den)})"
        return f"(-({text}))" if coeff == -1 else f"({text})"

    def _print_Pow(self, e, rational=False):
        base, exp = e.args
        q = int(exp.q) if exp.is_Rational else 0
        if not (q >= 1 and q & (q - 1) == 0):  # issue 17: b**e = exp(e log b) (eq 51's SNR)
            if base is sp.E:
                return f"_exp({self._print(exp)})"
            return f"_exp({self._print(exp)} * _log({self._print(base)}))"
        n = int(exp.p)
        b = self._print(base)
        for _ in range(q.bit_length() - 1):
            b = f"_sqrt({b})"
        m = abs(n)
        power = b if m == 1 else f"_sqr({b})" if m == 2 else f"_pow({b}, {m})"
        return f"(1 / {power})" if n < 0 else power

    def _print_Abs(self, e):
        return f"abs(_arb({self._print(e.args[0])}))"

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

    def _print_log(self, e):
        if len(e.args) != 1:
            return self._print(sp.log(e.args[0]) / sp.log(e.args[1]))
        return f"_log({self._print(e.args[0])})"

    def _print_exp(self, e):  # issue 17 (eq 51)
        return f"_exp({self._print(e.args[0])})"

    def _print_DiracDelta(self, e):  # issue 17: the derivative of a kink of eq 51's SNR
        k = int(e.args[1]) if len(e.args) > 1 else 0
        return f"_dirac({self._print(e.args[0])}, {k})"

    def _print_erfc(self, e):
        return f"_erfc({self._print(e.args[0])})"

    def _print_Piecewise(self, e):
        pairs = ", ".join(f"({self._print(v)}, {self._print(c)})" for v, c in e.args)
        return f"_piecewise({pairs})"

    def _print_UnitX(self, e):
        return f"_unit_x({self._print(e.args[0])}, {self._print(e.args[1])})"

    def _print_UnitY(self, e):
        return f"_unit_y({self._print(e.args[0])}, {self._print(e.args[1])})"

    # -- conditions ----------------------------------------------------------------------------
    def _print_Relational(self, c):
        fn = _RELATIONS.get(type(c))
        if fn is None:
            self._unsupported(c)
        return f"{fn}({self._print(c.lhs)}, {self._print(c.rhs)})"

    def _print_BooleanTrue(self, c):
        return "_TRUE"

    def _print_BooleanFalse(self, c):
        return "_FALSE"

    def _print_And(self, c):
        return f"({' & '.join(self._print(a) for a in c.args)})"

    def _print_Or(self, c):
        return f"({' | '.join(self._print(a) for a in c.args)})"

    def _print_Not(self, c):
        return f"(~{self._print(c.args[0])})"

    def _print_ITE(self, c):
        a, b, d = c.args
        return self._print(sp.Or(sp.And(a, b, evaluate=False),
                                 sp.And(sp.Not(a), d, evaluate=False), evaluate=False))

    def _print_Implies(self, c):
        a, b = c.args
        return self._print(sp.Or(sp.Not(a), b, evaluate=False))

    def _print_Xor(self, c):
        if len(c.args) != 2:
            self._unsupported(c)
        a, b = c.args
        return self._print(sp.Or(sp.And(a, sp.Not(b), evaluate=False),
                                 sp.And(sp.Not(a), b, evaluate=False), evaluate=False))

    def _print_Equivalent(self, c):
        if len(c.args) != 2:
            self._unsupported(c)
        return f"(~{self._print(sp.Xor(*c.args, evaluate=False))})"


@dataclass(frozen=True, eq=False)
class ArbCode:
    """Compiled arb code of expressions (or conditions): one function, two arithmetics.

    Attributes
    ----------
    args : tuple of Symbol
    source : str
    ball, interval : callable
        ``f(*values) -> tuple`` over arb balls / :class:`~.arb_endpoints.ArbInterval` values.
    directed : callable
        The same over :class:`~.directed.Batch` values (a batch of boxes in the fast
        directed-rounding arithmetic; raises :class:`~.directed.Unsupported` outside it).
    """

    args: tuple
    source: str
    ball: object
    interval: object
    directed: object = None


def _compile(source: str, name: str, namespace: dict):
    filename = f"<canav-checker-{name}-{next(_COUNTER)}>"
    code = compile(source, filename, "exec")
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    exec(code, namespace)  # noqa: S102 - our own generated source
    return namespace[name]


def arb_code(args, exprs, *, name: str = "f") -> ArbCode:
    """Compile SymPy expressions, or conditions, to the checker's arb evaluators.

    Parameters
    ----------
    args : sequence of Symbol
        Parameters, in order.
    exprs : sequence of sympy.Expr, or of conditions
        All expressions or all conditions (relations, And/Or/Not, True/False).
    name : str
        Name of the generated function.
    """
    args = tuple(args)
    items = [sp.sympify(e) for e in exprs]
    key = (args, tuple(items), name)
    if key not in _CACHE:
        if len(_CACHE) >= 256:
            _CACHE.clear()
        _CACHE[key] = _generate(args, items, name)
    return _CACHE[key]


def _generate(args, items, name) -> ArbCode:
    boolean = bool(items) and _is_condition(items[0])
    names = {a: f"_a{k}" for k, a in enumerate(args)}
    replacements, reduced = sp.cse(items, symbols=sp.numbered_symbols("_t"), order="canonical")
    temps = {s for s, v in replacements if _is_condition(v)}
    names.update({s: s.name for s, _ in replacements})
    pr = ArbCodePrinter(names, temps)
    body = [f"{s.name} = {pr._print(v)}" for s, v in replacements]
    outs = [pr._print(r) if boolean else f"_arb({pr._print(r)})" for r in reduced]
    lines = [f"def {name}({', '.join(names[a] for a in args)}):"]
    lines += [f"    {k} = {v}" for k, v in pr.constants.items()]
    lines += [f"    {b}" for b in body]
    lines.append(f"    return ({', '.join(outs)},)")
    source = "\n".join(lines) + "\n"
    return ArbCode(args, source, _compile(source, name, dict(arb_balls.NAMESPACE)),
                   _compile(source, name, arb_endpoints.namespace()),
                   _compile(source, name, dict(directed_runtime.NAMESPACE)))
