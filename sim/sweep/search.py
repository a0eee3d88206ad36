"""The search objective: per point, the largest value of a key that the robot survives.

The boundary need not be monotone (a push below a bisected limit was seen to fall), so the
search scans a grid from ``low`` to ``high`` first, takes the first grid value that fails,
and bisects between it and the grid value below it, down to the tolerance. The limit is the
largest surviving value found below the first failure; ``nonmonotone`` counts the grid values
above it that survived again (then the limit is conservative: a larger value can survive, but
a value between the limit and the first failure was not seen to). The resolution reported is
the final bracket width (the tolerance or less), or the grid step when the search is censored.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

#: how a search ended: the limit is bracketed, every value survived (the limit is >= high),
#: or even the lowest value failed (the limit is < low)
OUTCOMES = ("bracketed", "above-high", "below-low")


@dataclass(frozen=True)
class SearchResult:
    """The outcome of :func:`largest_surviving`.

    Attributes:
        limit: the largest value that survived below the first failure (None: low failed).
        first_fail: the smallest value that failed above it (None: every value survived).
        resolution: first_fail - limit when bracketed; else the grid step.
        runs: the runs made; nonmonotone: grid values above the first failing one that
            survived; outcome: one of :data:`OUTCOMES`.
        result: what ``evaluate`` returned at the limit (at ``low`` when low failed).
    """

    limit: float | None
    first_fail: float | None
    resolution: float
    runs: int
    nonmonotone: int
    outcome: str
    result: Any


def largest_surviving(evaluate: Callable[[float], tuple[bool, Any]], low: float, high: float,
                      grid: int, tolerance: float) -> SearchResult:  # fmt: skip
    """Grid scan then bisection (see the module docstring).

    Args:
        evaluate: value -> (survived, result) of one run.
        low, high: the range searched; grid: the values scanned first (>= 2, low and high
            among them); tolerance: the bracket width where bisection stops (> 0).
    """
    values = [float(v) for v in np.linspace(low, high, grid)]
    step = values[1] - values[0]
    outcomes = [evaluate(v) for v in values]
    runs = len(values)
    fails = [i for i, (ok, _) in enumerate(outcomes) if not ok]
    if not fails:
        return SearchResult(high, None, step, runs, 0, "above-high", outcomes[-1][1])
    f = fails[0]
    nonmonotone = sum(1 for ok, _ in outcomes[f + 1 :] if ok)
    if f == 0:
        return SearchResult(None, low, step, runs, nonmonotone, "below-low", outcomes[0][1])
    lo, hi = values[f - 1], values[f]
    best = outcomes[f - 1][1]
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        ok, res = evaluate(mid)
        runs += 1
        if ok:
            lo, best = mid, res
        else:
            hi = mid
    return SearchResult(lo, hi, hi - lo, runs, nonmonotone, "bracketed", best)
