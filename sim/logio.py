"""Run outputs: ``trajectory.csv`` (one row per control tick) and ``run.json``, written atomically.

The CSV has a header row with the names of docs/conventions.md, section 6 (t, x, theta_w, q0,
q1.., dx, dq0, dq1.., tau_w, tau1.., q0_cmd, x_cog, z_cog, x_cog_cmd, z_cog_cmd, v_cmd), SI units
with angles in rad. :func:`write_run` fills a temporary folder next to the target and renames it at
the end, so an interrupted or failed run leaves no half-written folder behind.
"""

from __future__ import annotations

import csv
import json
import os
import platform
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .runner import RunLog


def package_versions() -> dict[str, str]:
    """Versions of Python and the packages a run depends on."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for dist in ("twmm-wbc", "pin", "numpy", "qpsolvers", "osqp", "daqp", "meshcat"):
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:
            out[dist] = "not installed"
    return out


def write_csv(log: RunLog, path: Path) -> None:
    """Write the trajectory (header row, then one row per tick)."""
    names = list(log.columns)
    data = np.column_stack([log.columns[n] for n in names])
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in data:
            w.writerow([repr(float(v)) for v in row])


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a trajectory written by :func:`write_csv` back into columns."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    return {name: body[:, i] for i, name in enumerate(header)}


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if np.isfinite(v) else str(v)
    if isinstance(obj, (np.integer, int, bool, str)) or obj is None:
        return obj.item() if isinstance(obj, np.generic) else obj
    if hasattr(obj, "__dataclass_fields__"):
        return _jsonable({k: getattr(obj, k) for k in obj.__dataclass_fields__})
    return str(obj)


def make_staging_dir(out_dir: Path) -> Path:
    """A hidden temporary folder beside ``out_dir`` (same file system, so it can be renamed
    onto it), with the permissions a normal ``mkdir`` would give."""
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)
    return tmp


def write_run(
    out_dir: Path,
    log: RunLog,
    info: dict,
    extra: Callable[[Path], None] | None = None,
) -> Path:
    """Write ``trajectory.csv``, ``run.json`` (and whatever ``extra(tmp)`` adds) atomically.

    Args:
        out_dir: the folder to create; it must not exist yet.
        info: what goes into run.json (scenario, parameters, metrics, ...); versions are added.
        extra: called with the temporary folder to add files (the plot, an HTML recording).
    """
    out_dir = Path(out_dir)
    if out_dir.exists():
        raise FileExistsError(f"--out: {out_dir} exists already; give a new folder")
    tmp = make_staging_dir(out_dir)
    try:
        write_csv(log, tmp / "trajectory.csv")
        payload = dict(info)
        payload["versions"] = package_versions()
        (tmp / "run.json").write_text(json.dumps(_jsonable(payload), indent=2) + "\n")
        if extra is not None:
            extra(tmp)
        os.replace(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out_dir
