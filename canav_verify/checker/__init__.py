"""The independent checker: re-verify a certificate sharing no code path with the engine.

It shares only the certificate format (:mod:`canav_verify.certificates.schema`), the SymPy model
and the conditions' re-check rules (:mod:`canav_verify.certificates.conditions`). It has its own
regions built from the names a certificate records (:mod:`.regions`), its own tree reader
(:mod:`.tree`), its own arb code printer, a SymPy ``CodePrinter`` (:mod:`.printer`, run in arb
balls :mod:`.balls` and in exact-end-point intervals :mod:`.intervals`) and its own replay
(:mod:`.replay`). ``tests/test_checker_imports.py`` fails if anything here imports the engine.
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
