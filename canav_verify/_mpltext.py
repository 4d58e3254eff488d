"""Text for matplotlib labels, drawn literally (user-given names may contain ``$``)."""

from __future__ import annotations

__all__ = ["plain"]


def plain(text: str) -> str:
    """``text`` for a matplotlib label, drawn literally: ``$`` would start mathtext (and a name
    like ``$\\x$`` would fail to parse)."""
    return str(text).replace("$", r"\$")
