"""Small file helpers: atomic writes (DESIGN 3.5: temporary file, then rename) and whole output
folders that appear at once (issue 20 item 3)."""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import tempfile
from pathlib import Path

from canav_verify.errors import CanavError

__all__ = ["CERTIFY_FILES", "atomic_write_bytes", "atomic_write_text", "check_replaceable",
           "staged_folder"]

CERTIFY_FILES = ("certificate.json", "report.html", "report.pdf")
"""What ``canav certify --out`` writes: a folder holding only these may be replaced."""


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically: a temporary file in the same folder, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def check_replaceable(out, own=CERTIFY_FILES, option: str = "--out") -> None:
    """Refuse to replace an existing folder that holds anything but ``own`` files.

    Raises
    ------
    CanavError
        One line naming ``option`` and the first foreign entries.
    """
    out = Path(out)
    if not out.is_dir():
        return
    foreign = sorted(e.name for e in out.iterdir() if e.name not in own or not e.is_file())
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise CanavError(f"{option}: {str(out)!r} holds files that certify does not write "
                         f"({shown}); give a new or empty folder, or a previous --out folder")


@contextlib.contextmanager
def _locked(folder: Path):
    """An exclusive ``flock`` on ``folder`` (released when the process dies)."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


@contextlib.contextmanager
def _signals_held():
    """Hold SIGTERM and SIGINT (delivered after the block): the two renames are not split."""
    held = {signal.SIGTERM, signal.SIGINT}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def staged_folder(out, own=CERTIFY_FILES):
    """Yield a fresh temporary folder beside ``out``; when the block succeeds, it replaces
    ``out`` by renames, so ``out`` only ever holds the files of one complete run.

    The replacement renames ``out`` aside, renames the new folder into place and removes the
    old one, under an exclusive lock on the parent folder (concurrent runs replace one after the
    other; the last one wins; SIGTERM and SIGINT wait until both renames are done). If the block
    fails or the process is killed, ``out`` is left as it was (SIGKILL leaves the hidden
    ``.NAME.tmp-*`` folder behind).

    Raises
    ------
    CanavError
        ``out`` holds files that are not ``own`` (see :func:`check_replaceable`).
    """
    out = Path(os.path.realpath(out))  # a symlink to a folder: replace the folder it names
    parent = out.parent
    parent.mkdir(parents=True, exist_ok=True)
    check_replaceable(out, own)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp creates 0700
        with _locked(parent), _signals_held():
            old = None
            if out.exists():
                check_replaceable(out, own)
                old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=parent))
                os.replace(out, old)  # onto the empty folder just made: atomic
            os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
