"""Shipped JSON Schemas of canav-verify's file formats; ``python -m canav_verify.schemas`` rewrites them."""

from __future__ import annotations

import json
from pathlib import Path

from canav_verify._io import atomic_write_text
from canav_verify.certificates.schema import certificate_json_schema
from canav_verify.workspace import workspace_json_schema

HERE = Path(__file__).parent


def write_schemas() -> list[Path]:
    """Regenerate every shipped schema from the models."""
    out = []
    for name, schema in current_schemas().items():
        path = HERE / name
        atomic_write_text(path, json.dumps(schema, indent=2, sort_keys=True) + "\n")
        out.append(path)
    return out


def current_schemas() -> dict:
    """File name -> JSON Schema, exported from the models now."""
    return {"workspace.schema.json": workspace_json_schema(),
            "certificate.schema.json": certificate_json_schema()}

