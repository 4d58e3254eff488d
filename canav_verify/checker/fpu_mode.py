"""The FPU rounding mode for the checker's fast arithmetic (C99 ``fesetround`` through ctypes).

The checker's vectorised intervals (:mod:`.directed`) compute each lower end with the FPU
rounding toward -inf and each upper end rounding toward +inf: a genuinely different arithmetic
from the engine's (round to nearest, then one ``nextafter`` outward). The mode is set around
each batch of numpy operations by :func:`rounding` and always restored (``try/finally``).

The mode constants come from the platform: the C header ``bits/fenv.h`` (``fenv.h``) when it is
installed, else the values the C library headers define for this architecture (glibc, musl and
Apple). Either way :func:`self_test` then proves on this machine that the modes take effect in
numpy, in its scalar and its SIMD loops (one element, 1031 contiguous, a strided view):
``1/3``, ``sqrt 2``, a subnormal quotient, a product and a sum round the right way, and the
mode is restored; when anything fails, :func:`available` is False and the checker uses arb
only. ``CANAV_CHECKER_ARITH=arb`` forces arb.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import platform
import re
from fractions import Fraction
from pathlib import Path

import numpy as np

__all__ = ["DOWN", "UP", "available", "reason", "rounding", "self_test"]

_HEADERS = ("/usr/include/{m}-linux-gnu/bits/fenv.h", "/usr/include/bits/fenv.h",
            "/usr/include/fenv.h")
_KNOWN = {  # (macro values as the C library headers define them): DOWNWARD, UPWARD, TONEAREST
    "x86_64": (0x400, 0x800, 0), "amd64": (0x400, 0x800, 0), "i686": (0x400, 0x800, 0),
    "aarch64": (0x800000, 0x400000, 0), "arm64": (0x800000, 0x400000, 0),
    "ppc64le": (3, 2, 0), "s390x": (3, 2, 0), "riscv64": (2, 3, 0),
}


def _from_header() -> tuple | None:
    m = platform.machine()
    for pattern in _HEADERS:
        p = Path(pattern.format(m=m))
        try:
            text = p.read_text(errors="replace")
        except OSError:
            continue
        found = {k: int(v, 0) for k, v in re.findall(
            r"#\s*define\s+FE_(DOWNWARD|UPWARD|TONEAREST)\s+(0x[0-9a-fA-F]+|\d+)\b", text)}
        if len(found) == 3:
            return found["DOWNWARD"], found["UPWARD"], found["TONEAREST"]
    return None


def _libm():
    name = ctypes.util.find_library("m") or ctypes.util.find_library("c")
    lib = ctypes.CDLL(name) if name else ctypes.CDLL(None)
    lib.fesetround.argtypes, lib.fesetround.restype = [ctypes.c_int], ctypes.c_int
    lib.fegetround.argtypes, lib.fegetround.restype = [], ctypes.c_int
    return lib


try:
    _LIB = _libm()
    _MODES = _from_header() or _KNOWN.get(platform.machine().lower())
except (OSError, AttributeError):  # no C library with fesetround: arb only
    _LIB, _MODES = None, None

DOWN = _MODES[0] if _MODES else None
UP = _MODES[1] if _MODES else None


@contextlib.contextmanager
def rounding(mode: int):
    """Run the body with the FPU rounding ``mode`` (:data:`DOWN` or :data:`UP`), then restore
    the previous mode, also when the body raises."""
    old = _LIB.fegetround()
    if _LIB.fesetround(mode) != 0:
        raise OSError(f"fesetround({mode}) failed")
    try:
        yield
    finally:
        _LIB.fesetround(old)


def _checks() -> str:
    """The empty string when every check passes, else the first one that failed."""
    if _LIB is None or _MODES is None:
        return f"no fesetround or no known rounding-mode constants on {platform.machine()}"
    if _LIB.fegetround() != _MODES[2]:
        return "the FPU is not in round-to-nearest at start-up"
    # one element (numpy's scalar loops), 1031 contiguous and a strided view (its SIMD loops)
    for n, step in ((1, 1), (1031, 1), (2062, 2)):
        why = _check_arrays(n, step)
        if why:
            return f"{why} (numpy arrays of {n // step}, stride {step})"
    return ""


def _check_arrays(n: int, step: int) -> str:
    def full(v):
        return np.full(n, v)[::step]

    one, three, two, tiny, big = full(1.0), full(3.0), full(2.0), full(5e-324), full(1 + 2**-52)
    with np.errstate(all="ignore"):
        with rounding(DOWN):
            d3, ds, dt, dm, da = one / three, np.sqrt(two), tiny / two, big * big, one + tiny
        mid = _LIB.fegetround()
        with rounding(UP):
            u3, us, ut, um, ua = one / three, np.sqrt(two), tiny / two, big * big, one + tiny
    if mid != _MODES[2] or _LIB.fegetround() != _MODES[2]:
        return "the rounding mode was not restored"
    third, b2 = Fraction(1, 3), Fraction(float(big[0])) ** 2
    for arr in (d3, u3, ds, us, dt, ut, dm, um, da, ua):
        if np.unique(arr).size != 1:
            return "elements of one operation were rounded differently"
    tests = [
        (Fraction(float(d3[0])) < third < Fraction(float(u3[0])), "1/3 is not bracketed"),
        (Fraction(float(ds[0])) ** 2 < 2 < Fraction(float(us[0])) ** 2,
         "sqrt(2) is not bracketed"),
        (dt[0] == 0.0 and ut[0] == 5e-324, "a subnormal quotient is not rounded down and up"),
        (Fraction(float(dm[0])) < b2 < Fraction(float(um[0])), "a product is not bracketed"),
        (da[0] == 1.0 and ua[0] == np.nextafter(1.0, 2.0), "a sum is not rounded down and up"),
        (float((one / three)[0]) == 1.0 / 3.0, "round to nearest is not back"),
    ]
    for ok, why in tests:
        if not ok:
            return why
    return ""


_REASON = _checks()


def self_test() -> str:
    """Re-run the start-up checks; the empty string means the fast arithmetic is usable."""
    return _checks()


def available() -> bool:
    """True when the start-up self-test passed and ``CANAV_CHECKER_ARITH`` is not ``arb``."""
    return not _REASON and os.environ.get("CANAV_CHECKER_ARITH", "").lower() != "arb"


def reason() -> str:
    """Why the fast arithmetic is off (empty when it is on)."""
    if _REASON:
        return _REASON
    if os.environ.get("CANAV_CHECKER_ARITH", "").lower() == "arb":
        return "CANAV_CHECKER_ARITH=arb"
    return ""
