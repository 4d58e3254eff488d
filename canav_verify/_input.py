"""The one boundary for input files (issue 19 item 1): every file the command line reads goes
through :func:`read_text`, :func:`read_json` or :func:`read_toml`.

A file is read as bytes (at most :data:`MAX_FILE_BYTES`), decoded as UTF-8 (a leading BOM is
accepted), parsed, and walked once: nesting deeper than :data:`MAX_DEPTH`, strings longer than
:data:`MAX_STRING` and NaN or infinite numbers are refused. Every refusal is one
:class:`~canav_verify.errors.CanavError` line naming the file and the field (or the byte offset),
which the command line prints with exit 2.

:func:`check_out_dir` checks that an output folder can be created before any work starts, and
:func:`provenance_extras` gives the provenance fields of issue 19 (dirty flag, UTC time, SHA-256
of the input file).
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
import os
import subprocess
import tempfile
import tomllib
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from canav_verify.certificates.schema import SCHEMA_ID, CertificateModel
from canav_verify.errors import CanavError

__all__ = [
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_NAME",
    "MAX_STRING",
    "InputError",
    "check_out_dir",
    "check_tree",
    "load_certificate",
    "provenance_extras",
    "read_bytes",
    "read_json",
    "read_text",
    "read_toml",
    "sha256_file",
]

MAX_FILE_BYTES = 16 * 2**20
"""Largest input file but a certificate (16 MB)."""
MAX_CERTIFICATE_BYTES = 2**30
"""Largest certificate (1 GB): a team's navigation-function record can hold millions of leaves
(ref-two-robots-certified: about 180 MB of JSON); the committed ones are at most 6.4 MB."""
MAX_DEPTH = 64
"""Deepest nesting of tables/arrays (the certificates nest 9 deep)."""
MAX_STRING = 10_000
"""Longest string value or key, except under the fields of ``long_ok`` (a certificate's
``proof`` encodes its trees as long strings)."""
MAX_NAME = 200
"""Longest robot, obstacle or workspace name (enforced by the workspace schema)."""

_BOM = b"\xef\xbb\xbf"


class InputError(CanavError, ValueError):
    """An input file breaks a limit of the boundary: ``field`` names where (``""`` if nowhere).

    Parameters
    ----------
    what : str
        The file (e.g. ``"certificate 'c.json'"``).
    field : str
        Dotted path of the field, ``""`` for the whole file.
    message : str
    """

    def __init__(self, what: str, field: str, message: str):
        self.what, self.field, self.message = what, field, message
        super().__init__(f"{what}: {field}: {message}" if field else f"{what}: {message}")


def read_bytes(path, what: str, *, max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of ``path``, refused (one line) when unreadable or larger than ``max_bytes``.

    Parameters
    ----------
    path : path-like
    what : str
        What the file is (``"workspace"``, ``"certificate"``, ...), the first word of errors.
    max_bytes : int
        The size limit (16 MB; certificates :data:`MAX_CERTIFICATE_BYTES`).
    """
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(f"{what} {str(p)!r}", "", f"cannot read: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise InputError(f"{what} {str(p)!r}", "",
                         f"larger than {max_bytes // 2**20} MB ({len(data) - 1} bytes read)")
    return data


def read_text(path, what: str, *, max_bytes: int = MAX_FILE_BYTES) -> str:
    """The text of ``path`` decoded as UTF-8 (a leading BOM is dropped)."""
    data = read_bytes(path, what, max_bytes=max_bytes)
    if data.startswith(_BOM):
        data = data[len(_BOM):]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {str(path)!r}", "", f"not UTF-8 text (byte {exc.start}: "
                                                    f"{exc.reason})") from None


def _field(path: tuple) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else ("." if out else "") + str(part)
    return out


def check_tree(data: Any, what: str, *, long_ok: tuple[str, ...] = ()) -> Any:
    """Refuse nesting deeper than 64, strings over 10,000 characters and NaN or infinities.

    Parameters
    ----------
    data : parsed JSON/TOML
    what : str
        Prefix of the error lines.
    long_ok : tuple of str
        Top-level keys under which strings of any length are allowed.

    Returns
    -------
    ``data`` unchanged.
    """
    stack = [(data, (), 1)]
    while stack:
        node, path, depth = stack.pop()
        if depth > MAX_DEPTH:
            shown = _field(path[:4]) + ("..." if len(path) > 4 else "")
            raise InputError(what, shown, f"nested deeper than {MAX_DEPTH} levels")
        free = bool(path) and path[0] in long_ok
        if isinstance(node, dict):
            for k, v in node.items():
                if len(str(k)) > MAX_STRING and not free:
                    raise InputError(what, _field(path), f"has a key longer than {MAX_STRING} "
                                     "characters")
                stack.append((v, (*path, k), depth + 1))
        elif isinstance(node, list):
            stack.extend((v, (*path, i), depth + 1) for i, v in enumerate(node))
        elif isinstance(node, str):
            if len(node) > MAX_STRING and not free:
                raise InputError(what, _field(path), f"must have at most {MAX_STRING} "
                                 f"characters, got {len(node)}")
        elif isinstance(node, float) and not math.isfinite(node):
            raise InputError(what, _field(path), f"must be a finite number, got {node}")
    return data


def _constant(name: str) -> float:
    return float(name.replace("Infinity", "inf"))  # then refused by check_tree, with the field


def parse_json(text: str, what: str, *, long_ok: tuple[str, ...] = ()) -> Any:
    """Parse JSON text and :func:`check_tree` it."""
    try:
        data = json.loads(text, parse_constant=_constant)
    except json.JSONDecodeError as exc:
        raise InputError(what, "", f"not valid JSON: {exc}") from None
    except ValueError as exc:  # an integer of more than 4300 digits
        raise InputError(what, "", f"not valid JSON: {exc}".split(";")[0]) from None
    except RecursionError:
        raise InputError(what, "", f"nested deeper than {MAX_DEPTH} levels") from None
    return check_tree(data, what, long_ok=long_ok)


def parse_toml(text: str, what: str) -> Any:
    """Parse TOML text and :func:`check_tree` it."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(what, "", f"not valid TOML: {exc}") from None
    except ValueError as exc:  # an integer of more than 4300 digits
        raise InputError(what, "", f"not valid TOML: {exc}".split(";")[0]) from None
    except RecursionError:
        raise InputError(what, "", f"nested deeper than {MAX_DEPTH} levels") from None
    return check_tree(data, what)


def read_json(path, what: str, *, long_ok: tuple[str, ...] = (),
              max_bytes: int = MAX_FILE_BYTES) -> Any:
    """Read, decode, parse and check a JSON file (the errors name ``what`` and the file)."""
    return parse_json(read_text(path, what, max_bytes=max_bytes), f"{what} {str(path)!r}",
                      long_ok=long_ok)


def read_toml(path, what: str) -> Any:
    """Read, decode, parse and check a TOML file."""
    return parse_toml(read_text(path, what), f"{what} {str(path)!r}")


def load_certificate(path) -> dict:
    """Read a ``certificate.json`` through the boundary and validate it against the schema.

    Returns
    -------
    dict
        The parsed certificate (the checker re-verifies its content).

    Raises
    ------
    InputError
        Unreadable, not UTF-8, not JSON, over a limit, or not a ``canav-certificate/1``
        certificate (the message names the first offending field).
    """
    what = f"certificate {str(path)!r}"
    data = read_json(path, "certificate", long_ok=("proof",), max_bytes=MAX_CERTIFICATE_BYTES)
    if not isinstance(data, dict):
        raise InputError(what, "", f"not a {SCHEMA_ID} certificate (a JSON object is needed, "
                                   f"got {type(data).__name__})")
    try:
        CertificateModel.model_validate(data)
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        field = _field(tuple(err["loc"]))
        raise InputError(what, field, f"{err['msg'].lower()} (not a {SCHEMA_ID} "
                                      "certificate)") from None
    return data


def sha256_file(path) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def check_out_dir(path, option: str = "--out") -> Path:
    """Refuse, before any work, an output folder that cannot be created or written.

    The deepest existing ancestor must be a folder in which a folder can be created (tried
    with a temporary folder, removed at once); an existing ``path`` must be a folder.

    Raises
    ------
    CanavError
        One line naming ``option``.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise CanavError(f"{option}: {str(p)!r} exists and is not a folder")
    probe_in = p if p.exists() else p.absolute().parent
    while not probe_in.exists():
        probe_in = probe_in.parent
    if not probe_in.is_dir():
        raise CanavError(f"{option}: cannot create {str(p)!r}: {str(probe_in)!r} is not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".canav-probe-", dir=probe_in))
    except OSError as exc:
        raise CanavError(f"{option}: cannot write in {str(probe_in)!r}: "
                         f"{exc.strerror or exc}") from None
    return p


def provenance_extras(workspace_path=None, *, repo=None) -> dict[str, Any]:
    """Provenance fields of issue 19: UTC time, SHA-256 of the workspace file, git dirty flag.

    Parameters
    ----------
    workspace_path : path-like or bytes, optional
        The workspace file read, or its bytes (a bundled scenario's text); ``None`` for an
        in-memory workspace.
    repo : path-like, optional
        Folder of the git checkout (default: the package's folder).

    Returns
    -------
    dict
        ``created_utc`` (ISO 8601, seconds), ``workspace_sha256`` (or ``None``) and
        ``git_dirty`` (``True``/``False``, ``None`` outside a git checkout). ``created_utc`` is
        the one field a byte-identical staleness check must ignore.
    """
    now = datetime.datetime.now(datetime.UTC).replace(microsecond=0)
    repo = Path(repo) if repo is not None else Path(__file__).resolve().parent
    try:
        # the package's own source only: regenerating the committed artifacts (certificates/,
        # reports/) must not mark the later ones dirty
        status = subprocess.run(["git", "-C", str(repo), "status", "--porcelain",
                                 "--untracked-files=no", "--", "."], capture_output=True,
                                text=True, timeout=10)
        dirty = bool(status.stdout.strip()) if status.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        dirty = None
    return {
        "created_utc": now.isoformat().replace("+00:00", "Z"),
        "workspace_sha256": (None if workspace_path is None else
                             hashlib.sha256(workspace_path).hexdigest()
                             if isinstance(workspace_path, bytes) else sha256_file(workspace_path)),
        "git_dirty": dirty,
    }
