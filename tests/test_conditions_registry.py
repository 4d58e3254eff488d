"""The registry of conditions: every module follows the protocol of conditions/__init__.py."""

from __future__ import annotations

import importlib

from canav_verify.certificates.conditions import CONDITIONS, QUANTITY_ORDER, by_key
from canav_verify.certificates.schema import ConditionsModel


def test_every_condition_has_the_protocol_and_its_schema_field():
    fields = ConditionsModel.model_fields
    assert [c.KEY for c in CONDITIONS] == list(fields)  # certificate order
    assert set(QUANTITY_ORDER) == set(CONDITIONS)
    for c in CONDITIONS:
        # optional for conditions of one receiver only (noise_goal, issue 17)
        assert fields[c.KEY].annotation in (c.MODEL, c.MODEL | None), c.KEY
        assert isinstance(c.TITLE, str) and c.TITLE
        for fn in ("quantities", "derive", "findings", "recheck", "advice"):
            assert callable(getattr(c, fn, None)), (c.KEY, fn)
        assert by_key(c.KEY) is c


def test_provers_are_named_not_imported():
    provers = [c for c in CONDITIONS if getattr(c, "PROVER", None)]
    assert [c.KEY for c in provers] == ["validity", "navigation", "moving_target"]
    for c in provers:
        module, _, func = c.PROVER.partition(":")
        assert callable(getattr(importlib.import_module(module), func))
        assert c.WEIGHT > 0
