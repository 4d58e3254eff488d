"""The independent checker: re-verify a certificate sharing no code path with the engine.

It shares only the certificate format (:mod:`canav_verify.certificates.schema`), the SymPy
model and the conditions' re-check rules (:mod:`canav_verify.certificates.conditions`). It has
its own regions built from the names a certificate records (:mod:`.rebuilt_regions`), its own
tree reader (:mod:`.tree_reader`), its own arb code printer, a SymPy ``CodePrinter``
(:mod:`.arb_code`, run in arb balls :mod:`.arb_balls`, in exact-end-point intervals
:mod:`.arb_endpoints` and, batched, in directed-rounding intervals :mod:`.directed` with the
FPU rounding mode of :mod:`.rounding`) and its own replay (:mod:`.leaf_replay`,
:mod:`.contraction_replay`, :mod:`.navigation_fast` before :mod:`.navigation_replay`).
``CANAV_CHECKER_ARITH=arb`` turns the fast arithmetic off.
``tests/test_checker_imports.py`` fails if anything here imports the engine.
"""

from canav_verify.checker.check import (
    REFINE_DEPTH,
    UNCHECKED,
    CheckItem,
    CheckReport,
    check_certificate,
    load_certificate,
)

__all__ = ["REFINE_DEPTH", "UNCHECKED", "CheckItem", "CheckReport", "check_certificate",
           "load_certificate"]
