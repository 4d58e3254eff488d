"""Kept for its import path: the checker is :mod:`canav_verify.checker`."""

from canav_verify.checker import (
    REFINE_DEPTH,
    UNCHECKED,
    CheckItem,
    CheckReport,
    check_certificate,
    load_certificate,
)

__all__ = ["REFINE_DEPTH", "UNCHECKED", "CheckItem", "CheckReport", "check_certificate",
           "load_certificate"]
