"""How the evaluation report writes numbers and tables, and names the detectors."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd


def number(x, digits: int = 3) -> str:
    """A table cell or a number in a sentence: "–" for none or NaN, powers of ten when very small or large."""
    if x is None:
        return "–"
    if isinstance(x, bool | np.bool_):
        return str(bool(x))
    if isinstance(x, int | np.integer):
        return str(int(x))
    x = float(x)
    if not math.isfinite(x):
        return "–"
    if x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e5):
        return f"{x:.2e}"
    return f"{x:.{digits}g}"


def markdown_table(frame: pd.DataFrame) -> str:
    """A markdown table of ``frame``, strings as they are and numbers through :func:`number`."""
    if frame.empty:
        return "_(no data)_\n"
    head = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = [
        "| " + " | ".join(v if isinstance(v, str) else number(v) for v in row) + " |"
        for row in frame.itertuples(index=False)
    ]
    return "\n".join([head, rule, *body]) + "\n"
