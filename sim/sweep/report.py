# Long file: the report's figures, tables and page, drawn from the same rows.
"""The report of a sweep: report.html (self-contained), PNGs and the worst cases as scenarios.

* ``survival.png``: the surviving fraction (status ``balanced``) overall and per value of
  each axis (random numbers in quintiles; a zip axis once, its paths' values together);
* ``metrics.png``: histograms of the main metrics (and of the search's limit), one colour per
  status (balanced, fallen, ...), stacked;
* ``heatmap.png``: for two numeric grid axes, the mean of the search's limit (the impulse
  [N s] for a push) or the surviving fraction per cell, one panel per value of the other grid
  axes;

Axes and titles name the key paths with their units (``plant.payload [kg]``: the spec's
``unit``, else the scenario key's, :mod:`.units`; a key without a known unit by its path only).
* ``estimates.png``: a run's final estimate of each inertial parameter against the plant's
  true value (the rows' ``est.*`` columns, issue 25), one scatter per parameter;
* ``cog_by_estimator.png``: with a ``controller.estimator`` axis, the true CoG x RMS after 3 s
  (:data:`COG_METRIC`, issue 25's window) of each estimator side by side, per balancer; the
  table of its median, p95, max and share under 3 mm per balancer (and estimator, when an axis
  varies it) is on the page whenever the rows have the metric;
* ``worst/point-N.toml``: the worst cases (fallen first, then the largest pitch error; the
  smallest limit for a search) as scenario files ``twmm run`` replays with the same numbers;
* ``report.html``: the tables and the images, embedded (base64), so it opens offline.
"""

from __future__ import annotations

import base64
import html
import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..scenario.parse import PAPER
from .run_point import ESTIMATE_COLUMNS, ESTIMATE_COLUMNS_3D, replay_scenario
from .spec import Axis, Point, SweepSpec, expand
from .tomlwrite import dumps
from .units import key_unit, labelled

#: the metrics with a histogram (those a run has)
HIST_METRICS = ("pitch_err_max_all_deg", "pitch_err_rms_deg", "cog_x_err_max_all_mm",
                "tau_w_peak", "q0_max_abs_deg", "N_min_share_of_weight", "base_travel_m",
                "search_limit", "search_limit_impulse_Ns")  # fmt: skip
#: the CoG metric of the per-estimator table and plot: the true CoG x RMS after 3 s [mm]
COG_METRIC = "cog_x_err_rms_after3_mm"
#: the estimator column's value in that table when no axis varies the estimator
SCENARIO_ESTIMATOR = "(scenario's)"
#: how many worst cases are written
WORST = 5
#: the most heat-map panels
MAX_PANELS = 12
#: the colour of each status in the histograms (another status: the next of :data:`_MORE`)
STATUS_COLOURS = {"balanced": "tab:green", "fallen": "tab:red", "sensor-fault": "tab:orange",
                  "slip": "tab:purple", "lift-off": "tab:brown", "error": "tab:gray"}  # fmt: skip
_MORE = ("tab:blue", "tab:pink", "tab:olive", "tab:cyan")


@dataclass
class Rows:
    """The rows as columns (lists), sorted by point."""

    cols: dict[str, list]

    @classmethod
    def from_table(cls, table) -> Rows:
        """From a pyarrow table."""
        return cls({k: table.column(k).to_pylist() for k in table.column_names})

    def __len__(self) -> int:
        return len(self.cols["point"])

    def get(self, name: str) -> list:
        return self.cols.get(name, [None] * len(self))


def survived(status) -> bool:
    """Whether a row's status counts as surviving."""
    return status == "balanced"


def _frac(statuses) -> tuple[float, int]:
    runs = [s for s in statuses if s != "error"]
    return (sum(map(survived, runs)) / len(runs) if runs else math.nan), len(runs)


def _label(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, tuple):
        return "(" + ", ".join(map(_label, v)) + ")"
    return str(v)


@dataclass
class AxisGroups:
    """The rows of one axis, grouped by its value.

    Attributes:
        name: the axis's column (a zip axis: its paths joined by `` + ``; a per-link list:
            one per item, ``path[i]``); label: the name with units, for plots;
        groups: (value label, row indices) per value: grid and choice values as they are (a
            zip axis's as a tuple), random numbers in quintiles.
    """

    name: str
    label: str
    groups: list[tuple[str, list[int]]]


def _belongs(col: str, path: str) -> bool:
    """Whether row column ``col`` holds values of key path ``path`` (itself, or an item)."""
    return col == path or col.startswith(path + "[")


def axis_label(axis: Axis, k: int = 0, name: str | None = None, factors: bool = False) -> str:
    """The label of path ``k`` of ``axis`` (``name``: one of its columns) with its unit.

    Args:
        axis: the axis; k: which of its paths; name: the text (default: the path).
        factors: the values shown are the axis's own (a relative axis's are factors of the
            base value: labelled ``(factor)``), not the rows' (which hold the values set).
    """
    text = name or axis.paths[k]
    if factors and axis.relative:
        return f"{text} (factor)"
    return labelled(text, axis.units[k] if k < len(axis.units) else None)


def _quintiles(values: list) -> list[tuple[str, list[int]]]:
    edges = np.quantile(np.array(values, dtype=float), np.linspace(0, 1, 6))
    groups = []
    for k in range(5):
        lo, hi = edges[k], edges[k + 1]
        idx = [i for i, v in enumerate(values) if lo <= v < hi or (k == 4 and v == hi)]
        groups.append((f"{lo:.4g}..{hi:.4g}", idx))
    return groups


def _by_value(values: list) -> list[tuple[str, list[int]]]:
    seen: dict[str, list[int]] = {}
    for i, v in enumerate(values):
        seen.setdefault(_label(v), []).append(i)
    return list(seen.items())


def axis_groups(spec: SweepSpec, rows: Rows) -> list[AxisGroups]:
    """The rows grouped per axis (:class:`AxisGroups`), in the spec's order: a zip axis once,
    its paths' values together; a per-link list one group per item."""
    out = []
    for axis in spec.axes:
        if len(axis.paths) > 1:  # zip: the i-th values of its paths together
            cols = [[c for c in rows.cols if _belongs(c, p)] for p in axis.paths]
            values = list(zip(*(rows.get(c) for cs in cols for c in cs), strict=True))
            label = " + ".join(axis_label(axis, k) for k in range(len(axis.paths)))
            out.append(AxisGroups(" + ".join(axis.paths), label,
                                  _by_value([tuple(v) for v in values])))  # fmt: skip
            continue
        for col in (c for c in rows.cols if _belongs(c, axis.paths[0])):
            values = rows.get(col)
            numeric = all(_is_number(v) for v in values)
            quintiles = axis.random and axis.kind != "choice" and numeric and len(set(values)) > 5
            groups = _quintiles(values) if quintiles else _by_value(values)
            out.append(AxisGroups(col, axis_label(axis, name=col), groups))
    return out


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_survival(spec: SweepSpec, rows: Rows, path: Path) -> None:
    """survival.png: overall and per axis value."""
    plt = _plt()
    status = rows.get("status")
    groups = axis_groups(spec, rows)
    n = 1 + len(groups)
    cols = min(n, 3)
    nrows = math.ceil(n / cols)
    fig, axs = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.2 * nrows), squeeze=False)
    overall, runs = _frac(status)
    ax = axs[0][0]
    ax.bar(["all"], [overall], color="tab:green")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"survival, all {runs} runs")
    for k, axis in enumerate(groups, start=1):
        ax = axs[k // cols][k % cols]
        grp = axis.groups
        fr = [_frac([status[i] for i in idx])[0] for _, idx in grp]
        ax.bar(range(len(grp)), fr, color="tab:blue")
        ticks = [g if len(g) <= 24 else g[:22] + "..." for g, _ in grp]
        ax.set_xticks(range(len(grp)), ticks, rotation=30, ha="right", fontsize=7)
        ax.set_ylim(0, 1.05)
        ax.set_title(axis.label, fontsize=9)
    for k in range(n, nrows * cols):
        axs[k // cols][k % cols].axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def status_colour(status: str, others: list[str]) -> str:
    """The histogram colour of ``status`` (:data:`STATUS_COLOURS`; ``others``: the statuses
    met so far without one, in order, each taking the next spare colour)."""
    if status in STATUS_COLOURS:
        return STATUS_COLOURS[status]
    if status not in others:
        others.append(status)
    return _MORE[others.index(status) % len(_MORE)]


def metric_series(rows: Rows) -> list[tuple[str, dict[str, list[float]]]]:
    """The histograms' data: per metric of :data:`HIST_METRICS` with a finite value, its
    finite values per status (statuses in the order of :data:`STATUS_COLOURS`, then as met)."""
    status = rows.get("status")
    order = list(STATUS_COLOURS)
    out = []
    for m in HIST_METRICS:
        by: dict[str, list[float]] = {}
        for s, x in zip(status, rows.get(m), strict=True):
            if x is not None and math.isfinite(x):
                by.setdefault(str(s), []).append(float(x))
        if by:
            ranked = sorted(by, key=lambda s: order.index(s) if s in order else len(order))
            out.append((m, {s: by[s] for s in ranked}))
    return out


def plot_metrics(rows: Rows, path: Path) -> list[str]:
    """metrics.png: a histogram of each metric of :data:`HIST_METRICS` with finite values,
    one colour per status (stacked; a legend names them); the metrics shown."""
    plt = _plt()
    shown = metric_series(rows)
    if not shown:
        return []
    cols = min(len(shown), 3)
    nrows = math.ceil(len(shown) / cols)
    fig, axs = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.0 * nrows), squeeze=False)
    others: list[str] = []
    for k, (m, by) in enumerate(shown):
        ax = axs[k // cols][k % cols]
        every = np.concatenate([np.asarray(v) for v in by.values()])
        bins = np.histogram_bin_edges(every, bins=min(30, max(5, every.size // 5)))
        ax.hist(list(by.values()), bins=bins, stacked=True, label=list(by),
                color=[status_colour(s, others) for s in by])  # fmt: skip
        ax.set_title(m, fontsize=9)
        ax.set_ylabel("runs", fontsize=8)
        ax.legend(fontsize=7)
    for k in range(len(shown), nrows * cols):
        axs[k // cols][k % cols].axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return [m for m, _ in shown]


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def heat_axes(spec: SweepSpec):
    """The heat map's axes: (x, y, others) as positions in the spec's grid axes (x and y the
    first two numeric grid axes of more than one value; a zip axis by its first path), or
    None."""
    grid = spec.grid_axes
    numeric = [k for k, a in enumerate(grid) if len(a.values) > 1
               and all(_is_number(_first(v, a)) for v in a.values)]  # fmt: skip
    if len(numeric) < 2:
        return None
    x, y = numeric[0], numeric[1]
    others = [k for k, a in enumerate(grid) if k not in (x, y) and len(a.values) > 1]
    return x, y, others


def _first(value, axis):
    """A grid value, or the first path's value of a zip axis's tuple."""
    return value[0] if len(axis.paths) > 1 else value


def _axis_name(axis) -> str:
    return "+".join(axis.paths)


def heat_labels(spec: SweepSpec) -> tuple[str, str] | None:
    """The heat map's (x, y) axis labels with units (a zip axis by its first path, the one its
    ticks show; the others named after it), or None (no heat map)."""
    found = heat_axes(spec)
    if found is None:
        return None
    grid = spec.grid_axes

    def label(axis: Axis) -> str:  # the ticks are the grid's values (factors if relative)
        rest = "".join(f" (with {p})" for p in axis.paths[1:])
        return axis_label(axis, 0, factors=True) + rest

    return label(grid[found[0]]), label(grid[found[1]])


def plot_heatmap(spec: SweepSpec, rows: Rows, path: Path) -> str | None:
    """heatmap.png (see the module docstring); what the colour is, or None (no 2-D grid)."""
    found = heat_axes(spec)
    if found is None:
        return None
    xk, yk, others = found
    grid_axes = spec.grid_axes
    xa, ya = grid_axes[xk], grid_axes[yk]
    xlabel, ylabel = heat_labels(spec)
    plt = _plt()
    if spec.search is not None:
        key = ("search_limit_impulse_Ns" if spec.search.impulse_duration_path
               else "search_limit")  # fmt: skip
        what = ("largest recovered push impulse [N s]" if key.endswith("Ns")
                else "largest surviving "
                + labelled(spec.search.path, key_unit(spec.search.path, spec.base)))  # fmt: skip
        what += "; >=: survived the whole range"
    else:
        key, what = "status", "survival fraction"
    values, outcome = rows.get(key), rows.get("search_outcome")
    # the rows of each cell, by the points' grid positions (not their values: relative axes
    # store the scaled value)
    cells: dict[tuple, list[int]] = {}
    for r, point in enumerate(rows.cols["point"]):
        pos = spec.grid_index(point)
        cells.setdefault((*(pos[k] for k in others), pos[yk], pos[xk]), []).append(r)
    combos = list(itertools.product(*(range(len(grid_axes[k].values)) for k in others)))
    combos = combos[:MAX_PANELS]
    grids, marks = [], []
    for combo in combos:
        grid = np.full((len(ya.values), len(xa.values)), np.nan)
        mark = np.full(grid.shape, "", dtype=object)
        for j in range(len(ya.values)):
            for i in range(len(xa.values)):
                idx = cells.get((*combo, j, i), [])
                if key == "status":
                    grid[j, i] = _frac([values[r] for r in idx])[0] if idx else np.nan
                    continue
                vs = [values[r] for r in idx if values[r] is not None]
                grid[j, i] = float(np.mean(vs)) if vs else np.nan
                if any(outcome[r] == "above-high" for r in idx):
                    mark[j, i] = ">="
                if any(outcome[r] == "below-low" for r in idx):
                    mark[j, i] = "<low"
        grids.append(grid)
        marks.append(mark)
    cols = min(len(combos), 3)
    nrows = math.ceil(len(combos) / cols)
    fig, axs = plt.subplots(nrows, cols, figsize=(4.6 * cols, 3.8 * nrows), squeeze=False)
    finite = [g[np.isfinite(g)] for g in grids]
    vmax = max((float(f.max()) for f in finite if f.size), default=1.0) or 1.0
    for k, (combo, grid, mark) in enumerate(zip(combos, grids, marks, strict=True)):
        ax = axs[k // cols][k % cols]
        im = ax.imshow(grid, origin="lower", aspect="auto", vmin=0.0, vmax=vmax, cmap="viridis")
        for j in range(grid.shape[0]):
            for i in range(grid.shape[1]):
                if np.isfinite(grid[j, i]) or mark[j, i]:
                    text = f"{grid[j, i]:.3g}" if np.isfinite(grid[j, i]) else ""
                    light = bool(np.isfinite(grid[j, i]) and grid[j, i] >= 0.6 * vmax)
                    ax.text(i, j, mark[j, i] + text, ha="center", va="center", fontsize=7,
                            color="k" if light else "w")  # fmt: skip
        ax.set_xticks(range(len(xa.values)), [_label(_first(v, xa)) for v in xa.values],
                      fontsize=7)  # fmt: skip
        ax.set_yticks(range(len(ya.values)), [_label(_first(v, ya)) for v in ya.values],
                      fontsize=7)  # fmt: skip
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel(ylabel, fontsize=8)
        title = ", ".join(f"{_axis_name(grid_axes[a])}="
                          f"{_label(_first(grid_axes[a].values[v], grid_axes[a]))}"
                          for a, v in zip(others, combo, strict=True))  # fmt: skip
        ax.set_title(title or what, fontsize=8)
        fig.colorbar(im, ax=ax, fraction=0.046)
    for k in range(len(combos), nrows * cols):
        axs[k // cols][k % cols].axis("off")
    fig.suptitle(what, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return what


def worst_rows(spec: SweepSpec, rows: Rows, count: int = WORST) -> list[int]:
    """The row indices of the worst cases: for a search, the smallest limits (below-low
    first); else the runs that did not survive (by point), then the largest whole-run pitch
    error. The ``count`` worst overall, then the worst of each value of a ``controller.*``
    grid axis not among them (so that each controller has its worst case). Error rows are not
    cases (they are listed apart)."""
    status = rows.get("status")
    idx = [i for i in range(len(rows)) if status[i] != "error"]
    if spec.search is not None:
        lim = rows.get("search_limit")
        idx.sort(key=lambda i: (-math.inf if lim[i] is None else lim[i], rows.cols["point"][i]))
    else:
        pitch = rows.get("pitch_err_max_all_deg")
        idx.sort(key=lambda i: (survived(status[i]),
                                -(pitch[i] if pitch[i] is not None else math.inf),
                                rows.cols["point"][i]))  # fmt: skip
    chosen = idx[:count]
    for axis in spec.grid_axes:
        if len(axis.paths) == 1 and axis.paths[0].startswith("controller."):
            col = rows.get(axis.paths[0])
            for value in axis.values:
                if not any(col[i] == value for i in chosen):
                    chosen += [i for i in idx if col[i] == value][:1]
    return chosen


def write_worst(spec: SweepSpec, rows: Rows, folder: Path) -> list[tuple[int, Path]]:
    """Write the worst cases as ``folder/point-N.toml``; (point, path) of each."""
    folder.mkdir(exist_ok=True)
    points: dict[int, Point] = {}
    chosen = worst_rows(spec, rows)
    wanted = {rows.cols["point"][i] for i in chosen}
    for p in expand(spec):
        if p.index in wanted:
            points[p.index] = p
    out = []
    for i in chosen:
        row = {k: v[i] for k, v in rows.cols.items()}
        p = points[row["point"]]
        data = dict(replay_scenario(p, row))
        data["name"] = f"{spec.name}-point-{p.index}"
        params = ", ".join(f"{k} = {_label(v)}" for k, v in p.params.items())
        header = (f"Sweep {spec.name}, point {p.index} (seed {p.seed}): {params}\n"
                  f"status {row.get('status')}; pitch_err_max_all_deg "
                  f"{row.get('pitch_err_max_all_deg')!r}\n"
                  f"replay: twmm run point-{p.index}.toml")  # fmt: skip
        if spec.search is not None:
            header += f"\nsearch: {spec.search.path} at the limit found, {row['search_limit']!r}"
        path = folder / f"point-{p.index}.toml"
        path.write_text(dumps(data, header))
        out.append((p.index, path))
    return out


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(path.stem)}" src="data:image/png;base64,{data}">'


def _table(header: list[str], body: list[list]) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    rows = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>"
                   for r in body)  # fmt: skip
    return f"<table><tr>{head}</tr>{rows}</table>"


def true_parameters(rows: Rows, robot=None) -> dict[str, np.ndarray]:
    """What each estimated parameter is on the plant of every row, from its ``plant.*``
    columns against the shipped robot (a :class:`~twmm_wbc.robot.robot.Robot`; None: the
    paper robot): link k's
    mass correction (the row's link mass less the model's) [kg], the payload [kg] (``plant.
    payload``, or a 3D study's ``plant.payloads[0].mass``, picked up unknown), the body's first
    moment across its axis (0: the body CoM is on it) [kg m]. Missing columns: no
    correction."""
    from twmm_wbc.robot.loading import load_robot

    robot = load_robot() if robot is None else robot
    masses = [robot.model.inertias[j].mass for j in robot.arm_ids]
    n = len(rows)

    def col(name: str, default: float) -> np.ndarray:
        if name not in rows.cols:
            return np.full(n, default)
        return np.array([default if v is None else v for v in rows.cols[name]], dtype=float)

    dm = [col(f"plant.link_masses[{k}]", m) - m for k, m in enumerate(masses)]
    out = {f"link{k + 1}_dm": dm[k] for k in range(len(masses))}
    out["payload_mass"] = col("plant.payload", 0.0) + col("plant.payloads[0].mass", 0.0)
    out["body_dsx"] = np.zeros(n)
    return out


def plot_estimates(rows: Rows, path: Path, robot=None) -> bool:
    """estimates.png: estimated against true value per parameter (rows with an estimate; the
    shipped ``robot``: see :func:`true_parameters`); False (nothing written) when no row has
    one."""
    truth = true_parameters(rows, robot)
    panels = []
    for name, true in truth.items():
        col = f"est.{name}"
        if col not in (*ESTIMATE_COLUMNS, *ESTIMATE_COLUMNS_3D) or col not in rows.cols:
            continue
        est = np.array([math.nan if v is None else v for v in rows.cols[col]], dtype=float)
        ok = np.isfinite(est)
        if ok.any():
            panels.append((name, true[ok], est[ok]))
    if not panels:
        return False
    plt = _plt()
    fig, axs = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.4), squeeze=False)
    for ax, (name, true, est) in zip(axs[0], panels, strict=True):
        lo, hi = min(true.min(), est.min()), max(true.max(), est.max())
        pad = 0.05 * (hi - lo) or 0.01
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="0.6", lw=1)
        ax.scatter(true, est, s=8)
        unit = "kg m" if name.startswith("body") else "kg"
        ax.set_xlabel(f"true {name} [{unit}]")
        ax.set_ylabel(f"estimated [{unit}]")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def cog_by_estimator(rows: Rows) -> list[list]:
    """Per balancer and estimator (the ``controller.*`` columns; without an estimator axis,
    :data:`SCENARIO_ESTIMATOR`): runs, median, p95 and max of the true CoG x RMS after 3 s
    (:data:`COG_METRIC`) [mm] and the share under 3 mm; [] when no row has the metric."""
    rms = _cog_metric(rows)
    est = rows.cols.get("controller.estimator", [SCENARIO_ESTIMATOR] * len(rows))
    bal = rows.cols.get("controller.balancer", ["-"] * len(rows))
    out = []
    for b in sorted(set(bal)):
        for e in sorted(set(est)):
            x = rms[[i for i in range(len(rows)) if bal[i] == b and est[i] == e]]
            x = x[np.isfinite(x)]
            if x.size:
                out.append([b, e, x.size, f"{np.median(x):.2f}", f"{np.percentile(x, 95):.2f}",
                            f"{x.max():.2f}", f"{np.mean(x < 3.0):.3f}"])  # fmt: skip
    return out


def _cog_metric(rows: Rows) -> np.ndarray:
    """The rows' :data:`COG_METRIC` [mm] (NaN where missing)."""
    return np.array([math.nan if v is None else v for v in rows.get(COG_METRIC)], float)


def plot_cog_by_estimator(rows: Rows, path: Path) -> bool:
    """cog_by_estimator.png: the CoG x RMS per estimator side by side, one panel per
    balancer; False without an estimator axis."""
    if "controller.estimator" not in rows.cols:
        return False
    est = rows.cols["controller.estimator"]
    bal = rows.cols.get("controller.balancer", ["-"] * len(rows))
    rms = _cog_metric(rows)
    names, ests = sorted(set(bal)), sorted(set(est))
    plt = _plt()
    fig, axs = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.4), squeeze=False)
    for ax, b in zip(axs[0], names, strict=True):
        data = [[r for r, bb, ee in zip(rms, bal, est, strict=True)
                 if bb == b and ee == e and math.isfinite(r)] for e in ests]  # fmt: skip
        ax.boxplot([d or [math.nan] for d in data])
        ax.set_xticks(range(1, len(ests) + 1), ests)
        ax.axhline(3.0, color="tab:red", lw=0.8)
        ax.set_title(b)
        ax.set_ylabel("CoG x RMS after 3 s [mm]")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def summary(spec: SweepSpec, rows: Rows) -> dict:
    """Counts per status, the surviving fraction overall and per axis value (``per_axis``:
    axis name -> [(value, survival, runs)], ``axis_labels``: axis name -> its label)."""
    status = rows.get("status")
    counts: dict[str, int] = {}
    for s in status:
        counts[s] = counts.get(s, 0) + 1
    overall, runs = _frac(status)
    groups = axis_groups(spec, rows)
    per_axis = {a.name: [(label, *_frac([status[i] for i in idx])) for label, idx in a.groups]
                for a in groups}  # fmt: skip
    outcomes: dict[str, int] = {}
    for s in rows.get("search_outcome") if spec.search is not None else ():
        if s is not None:
            outcomes[s] = outcomes.get(s, 0) + 1
    return {"points": len(rows), "counts": counts, "survival": overall, "runs": runs,
            "per_axis": per_axis, "axis_labels": {a.name: a.label for a in groups},
            "search_outcomes": outcomes}  # fmt: skip


def write_report(spec: SweepSpec, table, folder: Path, wall_time: float | None = None) -> dict:
    """Write the PNGs, worst/*.toml and report.html into ``folder``; the :func:`summary`.

    Args:
        spec: the sweep; table: its rows (pyarrow, sorted by point); folder: the output
            folder; wall_time: the sweep's wall time [s], for the page.
    """
    folder = Path(folder)
    rows = Rows.from_table(table)
    info = summary(spec, rows)
    images = []
    plot_survival(spec, rows, folder / "survival.png")
    images.append(folder / "survival.png")
    if plot_metrics(rows, folder / "metrics.png"):
        images.append(folder / "metrics.png")
    if plot_heatmap(spec, rows, folder / "heatmap.png") is not None:
        images.append(folder / "heatmap.png")
    from ..scenario.robots import load_robot3d

    # the estimates' truth: the study's robot as shipped (the paper robot on either plant)
    robot = load_robot3d(spec.base.get("robot", PAPER))
    if plot_estimates(rows, folder / "estimates.png", robot):
        images.append(folder / "estimates.png")
    if plot_cog_by_estimator(rows, folder / "cog_by_estimator.png"):
        images.append(folder / "cog_by_estimator.png")
    worst = write_worst(spec, rows, folder / "worst")
    took = f"; wall time {wall_time:.1f} s" if wall_time else ""
    parts = [f"<h1>Sweep {html.escape(spec.name)}</h1>",
             f"<p>base scenario {html.escape(spec.base_name)}; {info['points']} points; seed "
             f"{spec.seed}{took}</p>"]  # fmt: skip
    parts.append(_table(["status", "rows"], sorted(info["counts"].items())))
    parts.append(f"<p>survival (status balanced, of {info['runs']} runs without error): "
                 f"<b>{info['survival']:.3f}</b></p>")  # fmt: skip
    for col, vals in info["per_axis"].items():
        parts.append(f"<h3>per {html.escape(info['axis_labels'][col])}</h3>")
        parts.append(_table(["value", "survival", "runs"],
                            [[v, f"{f:.3f}", n] for v, f, n in vals]))  # fmt: skip
    if spec.search is not None:
        s = spec.search
        lim, res = rows.get("search_limit"), rows.get("search_resolution")
        nonmono = rows.get("search_nonmonotone")
        parts.append(
            f"<h3>search: largest surviving {html.escape(s.path)} in [{s.low:g}, {s.high:g}]"
            f"</h3><p>grid of {s.grid}, then bisection to {s.tolerance:g}; resolution (final "
            f"bracket) up to {max((r for r in res if r is not None), default=math.nan):.4g}; "
            f"{sum(1 for n in nonmono if n)} points had a surviving grid value above the "
            f"first failure (non-monotone boundary); "
            f"{sum(1 for v in lim if v is None)} failed even at the low end.</p>"
        )
    if by_estimator := cog_by_estimator(rows):
        parts.append(f"<h3>true CoG x RMS after 3 s [mm] ({COG_METRIC}) per balancer and "
                     "estimator</h3>"
                     + _table(["balancer", "estimator", "runs", "median", "p95", "max",
                               "share < 3 mm"], by_estimator))  # fmt: skip
    for img in images:
        parts.append(f"<h2>{img.stem}</h2>{_img(img)}")
    errors = [(rows.cols["point"][i], rows.get("error")[i]) for i in range(len(rows))
              if rows.get("status")[i] == "error"]  # fmt: skip
    if errors:
        parts.append("<h2>errors</h2>" + _table(["point", "error"], errors[:50]))
    if worst:
        body = []
        for p, path in worst:
            i = rows.cols["point"].index(p)
            body.append([p, rows.get("status")[i], _label(rows.get("pitch_err_max_all_deg")[i]),
                         _label(rows.get("search_limit")[i]), f"worst/{path.name}"])  # fmt: skip
        parts.append("<h2>worst cases</h2><p>replay: <code>twmm run worst/point-N.toml</code></p>"
                     + _table(["point", "status", "pitch max all [deg]", "search limit",
                               "file"], body))  # fmt: skip
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto}"
             "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;"
             "padding:2px 8px;text-align:right}img{max-width:100%}")  # fmt: skip
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>sweep "
            f"{html.escape(spec.name)}</title><style>{style}</style></head><body>"
            + "\n".join(parts) + "</body></html>\n")  # fmt: skip
    (folder / "report.html").write_text(page)
    info["worst"] = [p for p, _ in worst]
    return info
