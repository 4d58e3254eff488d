"""The input boundary (canav_verify._input): decoding, limits, strict types, --out checks."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest
import tomli_w

from canav_verify import _input
from canav_verify._input import (
    MAX_DEPTH,
    MAX_STRING,
    InputError,
    check_out_dir,
    load_certificate,
    parse_json,
    provenance_extras,
    read_text,
)
from canav_verify.certificates.bundled import bundled_names
from canav_verify.errors import CanavError, WorkspaceError
from canav_verify.scenarios import load_scenario
from canav_verify.workspace import Workspace, load_workspace

ROOT = Path(__file__).resolve().parents[1]
BASE = load_scenario("ref-two-robots-one-obstacle").to_dict()


def _nested(depth: int) -> str:
    """JSON with ``depth`` levels: depth 1 is ``[]``."""
    return "[" * depth + "]" * depth


def test_a_bom_is_accepted_and_the_file_is_the_same_workspace(tmp_path):
    p = tmp_path / "w.toml"
    p.write_bytes(b"\xef\xbb\xbf" + tomli_w.dumps(BASE).encode())
    assert load_workspace(p) == Workspace.from_dict(BASE)


@pytest.mark.parametrize("junk", [b"\xff", b"\xe9", b"\xc3\x28"])
def test_a_decode_error_names_the_file_and_the_byte_offset(tmp_path, junk):
    good = tomli_w.dumps(BASE).encode()
    at = good.index(b"radius")
    p = tmp_path / "w.toml"
    p.write_bytes(good[:at] + junk + good[at:])
    with pytest.raises(WorkspaceError) as info:
        load_workspace(p)
    msg = str(info.value)
    assert str(p) in msg and f"byte {at}:" in msg and "\n" not in msg


def test_depth_64_is_accepted_and_65_refused():
    assert parse_json(_nested(MAX_DEPTH), "x") is not None
    with pytest.raises(InputError, match="nested deeper than 64 levels"):
        parse_json(_nested(MAX_DEPTH + 1), "x")
    with pytest.raises(InputError, match="nested deeper than 64 levels"):
        parse_json(_nested(100_000), "x")  # the json module's RecursionError


def test_string_limit_is_10000_characters_except_where_allowed():
    ok = json.dumps({"a": "s" * MAX_STRING})
    assert parse_json(ok, "x")["a"] == "s" * MAX_STRING
    bad = json.dumps({"a": [{"b": "s" * (MAX_STRING + 1)}]})
    with pytest.raises(InputError) as info:
        parse_json(bad, "x")
    assert info.value.field == "a[0].b" and "got 10001" in info.value.message
    assert parse_json(json.dumps({"proof": {"t": "s" * 50_000}}), "x", long_ok=("proof",))


@pytest.mark.parametrize("text", ['{"a": NaN}', '{"a": [1, Infinity]}', '{"a": -Infinity}'])
def test_json_nan_and_infinities_are_refused_with_the_field(text):
    with pytest.raises(InputError, match=r"^x: a(\[1\])?: must be a finite number"):
        parse_json(text, "x")


def test_a_certificate_may_exceed_16_mb(tmp_path):
    # a team's NF record is ~180 MB: the size check lets it through to the JSON parser
    p = tmp_path / "big.json"
    p.write_bytes(b'{"schema": 1' + b" " * (_input.MAX_FILE_BYTES + 1) + b"}")
    with pytest.raises(InputError) as err:
        load_certificate(p)
    assert "larger than" not in str(err.value) and "schema" in str(err.value)


def test_files_over_16_mb_are_refused(tmp_path):
    p = tmp_path / "big.json"
    with open(p, "wb") as fh:
        fh.truncate(_input.MAX_FILE_BYTES + 1)  # sparse: nothing is written to disk
    with pytest.raises(InputError, match="larger than 16 MB"):
        read_text(p, "certificate")


@pytest.mark.parametrize("path, value, expect", [
    (("navigation", "kappa"), True, "navigation.kappa: must be a number, got True"),
    (("robots", 0, "radius"), "2", "robots[0].radius: must be a number, got '2'"),
    (("certification", "seed"), 1.0, "certification.seed: must be an integer, got 1"),
    (("certification", "max_boxes"), False, "certification.max_boxes: must be an integer"),
    (("channel", "enabled"), 1, "channel.enabled: must be true or false, got 1"),
    (("name",), 7, "name: must be a string, got 7"),
])
def test_types_are_strict(path, value, expect):
    d = json.loads(json.dumps(BASE))
    node = d
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    with pytest.raises(WorkspaceError) as info:
        Workspace.from_dict(d)
    assert str(info.value).startswith(expect)


def test_integers_are_numbers():
    d = json.loads(json.dumps(BASE))
    d["navigation"]["kappa"] = int(d["navigation"]["kappa"]) + 1
    assert Workspace.from_dict(d).navigation.kappa == float(d["navigation"]["kappa"])


@pytest.mark.parametrize("name", bundled_names())
def test_every_committed_certificate_passes_the_boundary(name):
    data = load_certificate(ROOT / "certificates" / name / "certificate.json")
    assert data["schema"] == "canav-certificate/1"


@pytest.mark.parametrize("text, field", [("{}", "schema"), ('{"schema": 1}', "schema"),
                                         ("[]", "")])
def test_not_a_certificate_is_one_line(tmp_path, text, field):
    p = tmp_path / "c.json"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        load_certificate(p)
    assert info.value.field == field and "not a canav-certificate/1 certificate" in str(
        info.value)


def test_check_out_dir(tmp_path):
    (tmp_path / "file").write_text("x")
    for bad in (tmp_path / "file", tmp_path / "file" / "sub", Path("/proc/canav-x")):
        with pytest.raises(CanavError, match="^--out: "):
            check_out_dir(bad)
    assert check_out_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert sorted(tmp_path.iterdir()) == [tmp_path / "file"]  # the probe left nothing
    if os.geteuid() != 0:  # root may write anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        with pytest.raises(CanavError, match="cannot write"):
            check_out_dir(ro / "x")


def test_provenance_extras(tmp_path):
    p = tmp_path / "w.toml"
    p.write_bytes(b"abc")
    extras = provenance_extras(p, repo=tmp_path)  # not a git checkout
    # SHA-256("abc") (FIPS 180-2, appendix B.1)
    assert extras["workspace_sha256"] == ("ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff"
                                          "61f20015ad")
    assert extras["git_dirty"] is None
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", extras["created_utc"])
    assert provenance_extras(None)["workspace_sha256"] is None
