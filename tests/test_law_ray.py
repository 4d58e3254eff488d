"""The scheduled and paper laws' unbounded required gain on a team's F3 (conditions.law_ray) and
its re-proof in the checker (checker.law_ray_replay): the claim against psi's own derivatives at
50 digits, tampered records refused, and a whole certificate that records it checks."""

from __future__ import annotations

import copy
from fractions import Fraction

import mpmath
import pytest
import sympy as sp

from canav_verify.certificates.conditions import moving_target as MT
from canav_verify.certificates.conditions.law_ray import prove_law_ray
from canav_verify.checker.law_ray_replay import _exact_zeros, recheck_law_ray
from canav_verify.pipeline import prepare
from canav_verify.scenarios import load_scenario

TEAM = "ref-two-robots-one-obstacle"


@pytest.fixture(scope="module")
def ray():
    p = prepare(load_scenario(TEAM))
    return p, prove_law_ray(p, epsilon=p.workspace.certification.epsilon)


def _q(v: str) -> mpmath.mpf:
    f = Fraction(v)
    return mpmath.mpf(f.numerator) / f.denominator


def _thresholds(p, rec, t) -> dict:
    """The gain above which ``d psi/dt < 0`` at ``p* + t v`` for the scheduled and paper laws,
    from SymPy's derivatives of ``psi = ln J - ln(beta')/kappa`` at 50 digits (``d psi/dt =
    -mu c ||grad_q psi||^2 + grad_x psi . Phi x``), with ``p*`` built from the scenario's own
    ``d = 5``, ``r_s = 4``: independent of the ray's mean-value argument and of ``R``'s form."""
    m, ws = p.model, p.workspace
    mpmath.mp.dps = 50
    d, r_s = mpmath.mpf(5), mpmath.mpf(4)
    h = mpmath.sqrt(r_s**2 - d**2 / 4)
    x = [mpmath.mpf(float.fromhex(a)) for a in rec["x"]]
    e1 = [_q(a) for a in rec["e1"]]
    e2, s = [-e1[1], e1[0]], _q(rec["sigma"])
    pt = [x[k] + h * e1[k] - d / 2 * e2[k] + t * (e1[k] + s * e2[k]) for k in range(2)] + \
         [x[k] + h * e1[k] + d / 2 * e2[k] + t * (e1[k] - s * e2[k]) for k in range(2)]
    subs = dict(zip(m.q, [sp.Float(mpmath.nstr(a, 50), 50) for a in pt], strict=True))
    subs.update(dict(zip(m.x, [sp.Float(mpmath.nstr(a, 50), 50) for a in x], strict=True)))
    k = sp.Rational(repr(ws.navigation.kappa))
    psi = sp.log(m.J) - sp.log(m.beta) / k

    def val(e):
        return mpmath.mpf(str(sp.N(e.xreplace(subs), 50)))

    gq = [val(sp.diff(psi, a)) for a in m.q]
    up = sum(val(sp.diff(psi, a)) * val(b) for a, b in zip(m.x, MT._phi_x(p), strict=True))
    J, B, kk = val(m.J), val(m.beta), mpmath.mpf(ws.navigation.kappa)
    phi = J / (J**kk + B) ** (1 / kk)
    g2 = sum(g * g for g in gq)
    return {"scheduled": up / (phi * g2), "paper": up / (phi * B / (J**kk + B) * g2)}


def test_the_required_gain_grows_like_one_over_t_at_50_digits(ray):
    p, rec = ray
    assert rec is not None and rec["laws"] == ["scheduled", "paper"] and rec["exponent"] == 1
    t0, c = float.fromhex(rec["t0"]), rec["c_lower"]
    seen = {"scheduled": [], "paper": []}
    for t in (t0, t0 / 10, t0 / 1000, t0 / 10**6):
        for law, g in _thresholds(p, rec, mpmath.mpf(t)).items():
            assert t * g >= c
            seen[law].append(t * g)
    for law, v in seen.items():
        assert max(v) / min(v) < 1.001, law  # exponent 1: t * gain settles (to 0.3091 here)
        assert min(v) < c * 1.001  # and c_lower is that limit, not a loose fraction of it


def test_the_checker_re_proves_the_ray(ray):
    p, rec = ray
    assert recheck_law_ray(p, rec, epsilon=p.workspace.certification.epsilon) == ""


@pytest.mark.parametrize("tamper", ["c_lower", "t0", "e1", "sigma", "h", "x", "laws", "pair",
                                    "missing"])
def test_tampered_rays_are_refused(ray, tamper):
    p, rec = ray
    bad = copy.deepcopy(rec)
    if tamper == "c_lower":
        bad["c_lower"] *= 1.01
    elif tamper == "t0":
        bad["t0"] = (1.0).hex()
    elif tamper == "e1":
        bad["e1"] = ["3/5", "4/5"] if rec["e1"] != ["3/5", "4/5"] else ["1", "0"]
    elif tamper == "sigma":
        bad["sigma"] = "-1/4"
    elif tamper == "h":
        bad["h"] = [rec["h"][1], rec["h"][1]]
    elif tamper == "x":
        bad["x"] = [(100.0).hex(), bad["x"][1]]
    elif tamper == "laws":
        bad["laws"] = ["psi", "scheduled"]
    elif tamper == "pair":
        bad["pair"] = [1, 0]
    else:
        del bad["h"]
    assert recheck_law_ray(p, bad, epsilon=p.workspace.certification.epsilon) != ""


def test_the_exact_zeros_fail_off_the_ring(ray):
    # the origin's J = N = grad_q J = 0 is checked in SymPy: with h^2 one unit larger the robots
    # sit off the sensing ring, and the check says no
    p, rec = ray
    x = tuple(Fraction(float.fromhex(a)) for a in rec["x"])
    e1 = tuple(Fraction(a) for a in rec["e1"])
    h2 = Fraction(4) ** 2 - Fraction(5) ** 2 / 4
    assert _exact_zeros(p, x, e1, h2)
    assert not _exact_zeros(p, x, e1, h2 + 1)


def test_no_ray_for_one_robot():
    p = prepare(load_scenario("ref-one-robot-certified-moving"))
    assert prove_law_ray(p, epsilon=p.workspace.certification.epsilon) is None


@pytest.mark.slow
def test_a_certificate_with_the_ray_checks_and_a_tampered_one_does_not():
    """ref-two-robots-one-obstacle at a small budget: the scheduled and paper laws are [+inf,
    +inf] and fail, with the ray; the whole certificate checks; a raised c_lower, or no ray
    behind the +inf, fails the check."""
    from canav_verify.certificates.certify import certify
    from canav_verify.checker import check_certificate

    cert = certify(load_scenario(TEAM), max_boxes=2000, navigation_max_boxes=2000)
    d = cert.model.model_dump(mode="json")
    mt = d["conditions"]["moving_target"]
    assert mt["law_ray"] is not None
    for law in ("scheduled", "paper"):
        rec = mt["laws"][law]
        assert (rec["log10_mu_min"]["lower"], rec["log10_mu_min"]["upper"]) == ("inf", "inf")
        assert rec["verdict"] == "fails"
    assert mt["laws"]["psi"]["log10_mu_min"]["lower"] != "inf"
    assert "moving-target-law-unbounded" in {f["kind"] for f in d["findings"]}
    r = check_certificate(d)
    assert r.ok, [(i.name, i.message) for i in r.failures]
    raised = copy.deepcopy(d)
    raised["conditions"]["moving_target"]["law_ray"]["c_lower"] *= 1.01
    assert not check_certificate(raised).ok
    gone = copy.deepcopy(d)
    gone["conditions"]["moving_target"]["law_ray"] = None
    assert not check_certificate(gone).ok
