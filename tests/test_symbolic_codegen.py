"""numpy_evaluator: every name compiles, shapes, parameters, source, argument checks."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp

from canav_verify.errors import ArgumentError
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario
from canav_verify.symbolic.codegen import (
    EXPRESSION_NAMES,
    _Printer,
    mpmath_function,
    numpy_evaluator,
    unit_x,
    unit_y,
)
from canav_verify.symbolic.logphi import LogPhiEvaluator
from canav_verify.symbolic.model import build_model
from canav_verify.symbolic.spec import ModelSpec

SPEC = ModelSpec(n_robots=2, robot_radii=(1.0, 1.0), obstacles=((-2.0, 9.0, 3.0),), R=25.0,
                 r_s=4.0, nu=10.0, d=5.0)
MODEL = build_model(SPEC)
Q = np.array([[-12.0, -3.0, -12.0, 3.0], [0.0, -10.0, 3.0, -12.0], [5.0, 5.0, -5.0, 5.0]])
X = np.array([6.0, 0.0])


def test_every_name_compiles_with_the_documented_shape():
    ev = numpy_evaluator(MODEL, EXPRESSION_NAMES)
    assert ev.parameters == ("kappa", "delta")
    out = ev(Q, X, kappa=3.0, delta=0.5)
    assert set(out) == set(EXPRESSION_NAMES)
    want = {"J": (3,), "grad_q_J": (3, 4), "grad_x_J": (3, 2), "hess_q_J": (3, 4, 4),
            "beta_terms": (3, 5), "g": (3, 1), "hess_q_phi": (3, 4, 4), "log_beta": (3,)}
    for name, shape in want.items():
        assert out[name].shape == shape, name
    for name, arr in out.items():
        assert np.all(np.isfinite(arr)), name
    assert ev.keys["beta_terms"] == ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3))
    # consistent with each other: beta' = prod beta'_ij, log beta' = sum log, phi^k relation
    assert np.allclose(out["beta"], np.prod(out["beta_terms"], axis=1), rtol=1e-12)
    assert np.allclose(out["log_beta"], np.log(out["beta"]), rtol=1e-12)
    assert np.allclose(out["grad_q_beta"], out["beta"][:, None] * out["grad_beta_over_beta"],
                       rtol=1e-10)
    phi = out["J"] / (out["J"] ** 3 + out["beta"]) ** (1 / 3)
    assert np.allclose(out["phi"], phi, rtol=1e-12)
    assert np.allclose(out["hess_q_phi"], np.swapaxes(out["hess_q_phi"], 1, 2), rtol=1e-9,
                       atol=1e-300)


def test_log_phi_evaluator_agrees_with_the_direct_forms_where_they_do_not_overflow():
    ev = numpy_evaluator(MODEL, ("phi", "grad_q_phi", "grad_x_phi"))
    out = ev(Q, X, kappa=2.0)
    res = LogPhiEvaluator(MODEL)(Q, X, kappa=2.0)
    assert np.allclose(np.exp(res.log_phi), out["phi"], rtol=1e-12)
    assert np.allclose(res.grad_q(), out["grad_q_phi"], rtol=1e-9, atol=1e-30)
    assert np.allclose(res.grad_x(), out["grad_x_phi"], rtol=1e-9, atol=1e-30)


def test_source_is_inspectable_and_cse_is_optional():
    a = numpy_evaluator(MODEL, ("J", "grad_q_J"))
    b = numpy_evaluator(MODEL, ("J", "grad_q_J"), cse=False)
    assert a.source.startswith("def ") and "x0 = " in a.source
    assert "x0 = " not in b.source
    assert "maximum(" in a.source  # Max(0, .) printed as numpy.maximum
    ra, rb = a(Q, X), b(Q, X)
    for k in ra:
        assert np.allclose(ra[k], rb[k], rtol=1e-13)


def test_broadcasting_of_constant_outputs_and_of_x():
    ev = numpy_evaluator(MODEL, ("grad_x_J", "beta_terms"))
    xs = np.tile(X, (3, 1))
    a, b = ev(Q, X), ev(Q, xs)
    assert np.array_equal(a["grad_x_J"], b["grad_x_J"])
    spec = ModelSpec(n_robots=1, robot_radii=(1,), obstacles=(), R=10, r_s=2, nu=1, d={})
    one = numpy_evaluator(build_model(spec), "hess_q_beta")  # entries are polynomials
    assert one(np.array([[1.0, 2.0], [0.0, 0.0]]), [0.0, 0.0])["hess_q_beta"].shape == (2, 2, 2)


def test_arguments_are_checked():
    with pytest.raises(ArgumentError, match="^names"):
        numpy_evaluator(MODEL, ("J", "not_a_name"))
    with pytest.raises(ArgumentError, match="^names"):
        numpy_evaluator(MODEL, ())
    with pytest.raises(ArgumentError, match="^model"):
        numpy_evaluator("model", "J")
    with pytest.raises(ArgumentError, match="^model: the spec has free parameters"):
        numpy_evaluator(build_model(ModelSpec.symbolic(2, 1)), "J")
    ev = numpy_evaluator(MODEL, "phi")
    with pytest.raises(ArgumentError, match="^kappa"):
        ev(Q, X)
    with pytest.raises(ArgumentError, match="^q"):
        ev(Q[:, :2], X, kappa=1.0)
    with pytest.raises(ArgumentError, match="^x"):
        ev(Q, np.zeros((2, 2)), kappa=1.0)
    with pytest.raises(ArgumentError, match="^delta"):
        ev(Q, X, kappa=1.0, delta=1.0)


def test_units_and_printer():
    with np.errstate(all="raise"):
        assert unit_x(np.array(0.0), np.array(0.0)) == 0.0
        assert unit_y(np.array(0.0), np.array(0.0)) == 0.0
        assert unit_x(np.array(5e-324), np.array(0.0)) <= 1.0
    assert unit_x(3.0, 4.0) == pytest.approx(0.6) and unit_y(3.0, 4.0) == pytest.approx(0.8)
    p = _Printer({"fully_qualified_modules": False, "inline": True,
                  "allow_unknown_functions": True})
    a, b = sp.symbols("a b")
    assert p.doprint(a**3) == "a*a*a"
    assert p.doprint((a + b) ** -2) == "1/((a + b)*(a + b))"
    assert p.doprint(sp.Heaviside(a, 1)) == "numpy.heaviside(a, 1.0)"
    assert p.doprint(sp.Max(0, a)) == "numpy.maximum(0, a)"


def test_erfc_of_the_communication_noise_receiver_is_vectorized():
    # paper-fig4's J contains erfc (eq 12's BER): the generated code must take arrays and
    # agree with a 50-digit mpmath evaluation of the same SymPy expression, row by row.
    model = prepare(load_scenario("paper-fig4")).model
    assert model.J.has(sp.erfc)
    ev = numpy_evaluator(model, ("J",))
    rng = np.random.default_rng(0)
    q = rng.uniform(-30.0, 30.0, size=(7, 2 * model.N))
    x = np.array([10.0, -5.0])
    with np.errstate(invalid="ignore"):  # unused Piecewise branches may be NaN
        J = ev(q, x)["J"]
    assert J.shape == (7,) and np.all(np.isfinite(J))
    mpJ = mpmath_function((*model.q, *model.x), model.J)
    with mpmath.workdps(50):
        ref = [float(mpJ(*row, *x)) for row in q]
    assert np.allclose(J, ref, rtol=1e-10)
