"""Hostile input at every subcommand (issue 19 item 1): exit 2, one line on stderr, no traceback,
nothing on stdout, no file written.

Hypothesis generates the files (non-UTF-8 bytes, a BOM before a bad field, deep nesting, huge
strings and files, wrong types, NaN and infinities, unknown keys, negative radii) and the bad
options; each example runs the command in-process through :func:`canav_verify.cli.main`.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import signal
import tempfile
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from canav_verify.cli import main
from canav_verify.scenarios import load_scenario

SETTINGS = settings(max_examples=4, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])

BASE = load_scenario("ref-two-robots-one-obstacle").to_dict()
CERT_KEYS = ("schema", "verdict", "certified", "workspace", "effective_workspace", "quantities",
             "conditions", "findings", "proof", "provenance")


def invoke(argv):
    """Run ``canav argv`` in-process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    old = signal.getsignal(signal.SIGTERM)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                main(list(argv))
                code = 0
            except SystemExit as exc:
                code = exc.code
    finally:
        signal.signal(signal.SIGTERM, old)
    return code, out.getvalue(), err.getvalue()


def assert_refused(argv, folder: Path):
    before = sorted(folder.rglob("*"))
    code, out, err = invoke(argv)
    assert code == 2, (argv, code, out[-500:], err[-500:])
    assert err.startswith("canav: error: ") and err.count("\n") == 1, err[-1000:]
    assert "Traceback" not in err and out == ""
    assert len(err) < 2000  # one readable line, not the offending value
    assert sorted(folder.rglob("*")) == before  # no file written


# ---------------------------------------------------------------- hostile workspace content
def _set(data, path, value):
    node = data
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value


NUMBERS = [("navigation", "kappa"), ("robots", 0, "radius"), ("workspace", "radius"),
           ("sensing", "r_s"), ("certification", "delta"), ("target", "region", "radius"),
           ("obstacles", 0, "radius"), ("robots", 1, "start", 0)]
INTEGERS = [("certification", "seed"), ("certification", "max_boxes")]
BOOLEANS = [("channel", "enabled"), ("channel", "shadowing", "enabled")]
TABLES = [(), ("navigation",), ("robots", 0), ("channel",), ("target", "region"),
          ("certification",), ("obstacles", 0)]
RADII = [("robots", 0, "radius"), ("obstacles", 0, "radius"), ("workspace", "radius"),
         ("target", "region", "radius")]


DATA_KINDS = ["type", "int", "bool", "nan", "key", "radius", "string", "name"]
FILE_KINDS = ["utf8", "bom", "deep", "huge", "digits"]


@st.composite
def bad_workspace_data(draw, kind=None):
    """A workspace dict with one defect of ``kind`` that the schema or the boundary must
    refuse."""
    d = copy.deepcopy(BASE)
    kind = kind or draw(st.sampled_from(DATA_KINDS))
    if kind == "type":  # booleans and strings are not numbers
        _set(d, draw(st.sampled_from(NUMBERS)), draw(st.sampled_from([True, False, "2", "1e3",
                                                                      [1.0], {}])))
    elif kind == "int":
        _set(d, draw(st.sampled_from(INTEGERS)), draw(st.sampled_from([1.5, True, "3"])))
    elif kind == "bool":
        _set(d, draw(st.sampled_from(BOOLEANS)), draw(st.sampled_from([1, 0, "true", "yes"])))
    elif kind == "nan":
        _set(d, draw(st.sampled_from(NUMBERS)),
             draw(st.sampled_from([float("nan"), float("inf"), -float("inf")])))
    elif kind == "key":
        path = draw(st.sampled_from(TABLES))
        node = d
        for part in path:
            node = node[part]
        node[draw(st.text("abcxyz_", min_size=1, max_size=8).map(lambda s: "zz" + s))] = 1
    elif kind == "radius":
        _set(d, draw(st.sampled_from(RADII)),
             -draw(st.floats(min_value=0, max_value=1e6, allow_nan=False)))
    elif kind == "string":  # 10,001 to 60,000 characters
        d["description"] = "x" * draw(st.integers(10_001, 60_000))
    else:  # names of 201 to 10,000 characters
        n = draw(st.integers(201, 10_000))
        target = draw(st.sampled_from(["name", "robot", "obstacle"]))
        if target == "name":
            d["name"] = "n" * n
        else:
            d["robots" if target == "robot" else "obstacles"][0]["name"] = "n" * n
    return d


@st.composite
def hostile_workspace_file(draw, kind):
    """(bytes, suffix) of a workspace file of defect ``kind`` that must be refused."""
    fmt = draw(st.sampled_from([".toml", ".json"]))

    def encode(d):
        return (tomli_w.dumps(d) if fmt == ".toml" else json.dumps(d)).encode("utf-8")

    if kind in DATA_KINDS:
        return encode(draw(bad_workspace_data(kind))), fmt
    if kind == "bom":  # the BOM is accepted: the bad field must still be named
        return b"\xef\xbb\xbf" + encode(draw(bad_workspace_data())), fmt
    if kind == "utf8":
        good = encode(BASE)
        at = draw(st.integers(0, len(good)))
        junk = draw(st.sampled_from([b"\xff", b"\xe9", b"\xc3\x28", b"\x80\x80", b"\xed\xa0\x80"]))
        if fmt == ".toml" and draw(st.booleans()):  # one Latin-1 e-acute in a comment
            return b"# caf\xe9\n" + good, fmt
        return good[:at] + junk + good[at:], fmt
    if kind == "deep":
        n = draw(st.sampled_from([65, 200, 5000, 100_000]))
        if fmt == ".json":
            return b'{"robots": ' + b"[" * n + b"]" * n + b"}", fmt
        return b"name = " + b"[" * n + b"]" * n + b"\n", fmt
    if kind == "digits":  # Python refuses integers of more than 4300 digits (a ValueError)
        digits = b"7" * draw(st.integers(4301, 20_000))
        return (b"seed = " + digits + b"\n" if fmt == ".toml" else b'{"seed": ' + digits + b"}"), fmt
    return b" " * (16 * 2**20 + 1), fmt  # one byte over 16 MB


WORKSPACE_COMMANDS = [
    lambda ws, out: ["validate", ws],
    lambda ws, out: ["certify", ws, "--out", out, "--no-report"],
    lambda ws, out: ["channel", ws, "--out", out],
    lambda ws, out: ["simulate", ws, "--out", out, "--runs", "1"],
    lambda ws, out: ["sweep", ws, "--param", "kappa=1:2:2", "--out", out],
]


@pytest.mark.parametrize("kind", DATA_KINDS + FILE_KINDS)
@SETTINGS
@given(data=st.data(), command=st.sampled_from(WORKSPACE_COMMANDS))
def test_hostile_workspace_files_are_refused_in_one_line(kind, data, command):
    content, suffix = data.draw(hostile_workspace_file(kind))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        ws = folder / f"w{suffix}"
        ws.write_bytes(content)
        assert_refused(command(str(ws), str(folder / "out")), folder)


# ---------------------------------------------------------------- hostile certificate files
@pytest.fixture(scope="module")
def small_certificate() -> dict:
    return json.loads(Path("certificates/ref-one-robot-empty/certificate.json").read_text())


CERT_KINDS = ["empty", "not-object", "missing", "type", "key", "utf8", "deep", "nan", "string",
              "digits"]


@st.composite
def hostile_certificate_file(draw, cert, kind):
    c = copy.deepcopy(cert)
    if kind == "empty":
        return b"{}"
    if kind == "not-object":
        return json.dumps(draw(st.sampled_from([[], 3, "certificate", None]))).encode()
    if kind == "missing":
        del c[draw(st.sampled_from(CERT_KEYS))]
    elif kind == "type":
        key, value = draw(st.sampled_from([("verdict", 3), ("certified", "maybe"),
                                           ("quantities", []), ("findings", {}),
                                           ("schema", "canav-certificate/2")]))
        c[key] = value
    elif kind == "key":
        c["zz_" + draw(st.text("abc", min_size=1, max_size=5))] = True
    elif kind == "utf8":
        raw = json.dumps(c).encode()
        at = draw(st.integers(0, len(raw)))
        return raw[:at] + b"\xff\xfe" + raw[at:]
    elif kind == "deep":
        n = draw(st.sampled_from([70, 3000, 100_000]))
        return b'{"findings": ' + b"[" * n + b"]" * n + b"}"
    elif kind == "nan":
        c["conditions"]["lemma4"]["kappa"] = float("nan")
    elif kind == "digits":
        return b'{"proof": ' + b"9" * draw(st.integers(4301, 20_000)) + b"}"
    else:
        c["findings"] = [{"kind": "x", "text": "t" * 20_000}]
    return json.dumps(c).encode()


CERTIFICATE_COMMANDS = [
    lambda cert, out: ["check", cert],
    lambda cert, out: ["report", cert, "--out", out],
    lambda cert, out: ["simulate", "ref-one-robot-empty", "--certificate", cert, "--out", out],
]


@pytest.mark.parametrize("kind", CERT_KINDS)
@SETTINGS
@given(data=st.data(), command=st.sampled_from(CERTIFICATE_COMMANDS))
def test_hostile_certificate_files_are_refused_in_one_line(small_certificate, kind, data,
                                                           command):
    content = data.draw(hostile_certificate_file(small_certificate, kind))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cert = folder / "certificate.json"
        cert.write_bytes(content)
        assert_refused(command(str(cert), str(folder / "out")), folder)


# ---------------------------------------------------------------- bad options and arguments
BAD_OPTIONS = [
    ["certify", "ref-one-robot-empty", "--budget-s", "-1"],
    ["certify", "ref-one-robot-empty", "--seed", "-3"],
    ["certify", "ref-one-robot-empty", "--max-boxes", "0"],
    ["certify", "ref-one-robot-empty", "--gap", "nan-ish"],
    ["certify", "paper-fig9"],
    ["certify", "ref-one-robot-empty", "--bogus"],
    ["check", "certificates/ref-one-robot-empty/certificate.json", "--prec", "2"],
    ["report", "certificates/ref-one-robot-empty/certificate.json", "--format", "xml"],
    ["sweep", "ref-one-robot-empty", "--what", "nothing", "--param", "kappa=1:2:2"],
    ["simulate", "ref-one-robot-empty", "--runs", "0"],
    ["simulate", "ref-one-robot-empty", "--integrator", "euler"],
    ["schema", "everything"],
    ["init", "no-such-scenario"],
    ["validate"],
    ["validate", "a", "b"],
    ["frobnicate"],
]
OUT_UNDER_A_FILE = [
    ["certify", "ref-one-robot-empty"], ["channel", "ref-one-robot-empty"],
    ["simulate", "ref-one-robot-empty"], ["derive"],
    ["sweep", "ref-one-robot-empty", "--param", "kappa=1:2:2"],
    ["report", "certificates/ref-one-robot-empty/certificate.json"],
]


@pytest.mark.parametrize("argv", BAD_OPTIONS, ids=" ".join)
def test_bad_options_are_refused_in_one_line(argv):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        code, out, err = invoke(argv)
        assert code == 2, (argv, code, err)
        assert err.startswith("canav: error: ") and err.count("\n") == 1, err
        assert out == "" and "Traceback" not in err
        assert list(folder.iterdir()) == []


@pytest.mark.parametrize("argv", OUT_UNDER_A_FILE, ids=" ".join)
@SETTINGS
@given(where=st.sampled_from(["file/sub", "file", "/proc/canav-out", "/proc/self/x/y"]))
def test_an_unwritable_out_is_refused_before_any_work(argv, where):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "file").write_text("a file, not a folder")
        out = where if where.startswith("/") else str(folder / where)
        assert_refused([*argv, "--out", out], folder)
