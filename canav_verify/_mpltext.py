"""Text for matplotlib labels, drawn literally: the one label-escaping function of every figure
(names are data, issue 20 item 4)."""

from __future__ import annotations

__all__ = ["MAX_LABEL", "plain"]

MAX_LABEL = 60
"""Longest label drawn (longer names are shortened with an ellipsis; the tables show them
whole): a 200-character name in a legend or title collapses the axes."""


def plain(text, limit: int | None = MAX_LABEL) -> str:
    """``text`` for a matplotlib label, drawn literally.

    ``$`` would start mathtext (and a name like ``$\\frac{$`` would fail to parse), so it is
    escaped; text longer than ``limit`` characters is cut to ``limit - 1`` and an ellipsis.

    Parameters
    ----------
    text : object
        Converted with ``str``.
    limit : int or None
        Longest result in characters, before escaping (None: no limit).
    """
    text = str(text)
    if limit is not None and len(text) > limit:
        text = text[: max(limit - 1, 0)] + "…"
    return text.replace("$", r"\$")
