"""The text of the ``twmm model`` reports, for every robot: aligned tables and fixed decimals."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["STATIC_PITCH_LABEL", "fixed", "format_table"]

#: Label of the static-equilibrium pitch in the text and the JSON of ``twmm model``.
STATIC_PITCH_LABEL = "static-equilibrium pitch (wheel torque 0, arm held)"


def format_table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> str:
    """Rows of strings as aligned columns under a header and a rule."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):
        return "  ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(header), rule, *(line(r) for r in rows)])


def fixed(x: float, digits: int) -> str:
    """``x`` with ``digits`` decimals, without a "-0.000" for values that round to zero."""
    return f"{round(x, digits) + 0.0:.{digits}f}"
