# Long file: every write of a run's outputs in one place, so that no caller half-writes.
"""Run outputs: ``trajectory.csv`` (one row per control tick) and ``run.json``, written atomically.

The CSV has a header row with the names of docs/conventions.md, section 6 (t, x, theta_w, q0,
q1.., dx, dq0, dq1.., tau_w, tau1.., q0_cmd, x_cog, z_cog, x_cog_cmd, z_cog_cmd, v_cmd), SI units
with angles in rad, each value as Python's shortest round-trip ``repr``. :data:`COLUMNS`
declares every column's unit (planar and 3D; the README's table, run.json's ``units``).

Atomic outputs: :class:`Outputs` stages every file or folder of a run beside its final place
(a hidden folder ``.<name>.XXXX`` beside the output folder, a hidden file beside an HTML file),
renames them all into place in :meth:`Outputs.commit`, and removes whatever it staged (and the
parent folders it created) if anything fails or the run is interrupted before that. The
trajectory is streamed into the staging folder while the run goes (:class:`TrajectoryWriter`),
so the run needs no copy of it in memory.

Every write error is an :class:`OSError` whose ``filename`` is the file being written (an error
of ``write()`` itself, such as a full disk, carries none otherwise).
"""

from __future__ import annotations

import contextlib
import csv
import errno
import functools
import json
import math
import os
import platform
import re
import shutil
import subprocess
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from .runner import RunLog

#: Every column of a trajectory (planar and 3D): (name, unit, log, meaning). ``q1..qn``
#: stands for q1, q2, ... (likewise dq, tau); ``log`` is ``planar``, ``3D`` or ``both``; the
#: unit ``-`` is a pure number (a code, a flag, a count, a ratio). The README's table of the
#: columns is this one (tests/test_logio.py checks it), run.json's ``units`` comes from it.
COLUMNS: tuple[tuple[str, str, str, str], ...] = (
    ("t", "s", "both", "time"),
    ("x", "m", "both", "axle position along world x"),
    ("y", "m", "3D", "axle position along world y"),
    ("psi", "rad", "3D", "heading (yaw)"),
    ("theta_w", "rad", "planar", "absolute wheel angle (x = R theta_w)"),
    ("theta_r", "rad", "3D", "right wheel angle"),
    ("theta_l", "rad", "3D", "left wheel angle"),
    ("q0", "rad", "both", "body pitch, > 0 leaning forward"),
    ("q1..qn", "rad", "both", "arm joint angles"),
    ("v", "m/s", "3D", "forward speed"),
    ("dx", "m/s", "both", "axle velocity along world x"),
    ("dy", "m/s", "3D", "axle velocity along world y"),
    ("dpsi", "rad/s", "3D", "yaw rate"),
    ("dq0", "rad/s", "both", "pitch rate"),
    ("dtheta_r", "rad/s", "3D", "right wheel rate"),
    ("dtheta_l", "rad/s", "3D", "left wheel rate"),
    ("dq1..dqn", "rad/s", "both", "arm joint rates"),
    ("tau_w", "N m", "planar", "wheel motor torque, both wheels together"),
    ("tau_r", "N m", "3D", "right wheel motor torque"),
    ("tau_l", "N m", "3D", "left wheel motor torque"),
    ("tau1..taun", "N m", "both", "arm joint torques"),
    ("N_r", "N", "3D", "ground's normal force on the right wheel"),
    ("N_l", "N", "3D", "ground's normal force on the left wheel"),
    ("Fx_r", "N", "3D", "right wheel's ground force, vehicle x (longitudinal)"),
    ("Fy_r", "N", "3D", "right wheel's ground force, vehicle y (lateral)"),
    ("Fx_l", "N", "3D", "left wheel's ground force, vehicle x (longitudinal)"),
    ("Fy_l", "N", "3D", "left wheel's ground force, vehicle y (lateral)"),
    ("contact", "-", "3D", "contact state: 0 ok, 1 slip, 2 lift-off"),
    ("v_cmd", "m/s", "both", "speed command (nan in pitch mode)"),
    ("w_cmd", "rad/s", "3D", "yaw-rate command"),
    ("q0_cmd", "rad", "both", "pitch command (velocity mode: the lean the outer loop asks)"),
    ("w_ref", "rad/s", "3D", "yaw-rate reference the heading loop follows"),
    ("margin", "-", "3D", "lateral margin: the inner wheel's share of its static load"),
    ("x_cog", "m", "both", "arm CoG x, vehicle frame (the plant's true one)"),
    ("y_cog", "m", "3D", "arm CoG y, vehicle frame"),
    ("z_cog", "m", "both", "arm CoG z, vehicle frame"),
    ("x_cog_cmd", "m", "both", "arm CoG x command (nan while a posture is held)"),
    ("y_cog_cmd", "m", "3D", "arm CoG y command"),
    ("z_cog_cmd", "m", "both", "arm CoG z command (nan while a posture is held)"),
    ("ee_window", "-", "3D", "end-effector window's index (-1: none)"),
    ("ee_x", "m", "3D", "end effector x, world frame (nan outside a window)"),
    ("ee_y", "m", "3D", "end effector y, world frame"),
    ("ee_z", "m", "3D", "end effector z, world frame"),
    ("ee_x_ref", "m", "3D", "end-effector target x, world frame"),
    ("ee_y_ref", "m", "3D", "end-effector target y, world frame"),
    ("ee_z_ref", "m", "3D", "end-effector target z, world frame"),
    ("ee_err", "m", "3D", "end-effector position error of the controller"),
    ("ee_rot_err", "rad", "3D", "end-effector orientation error (nan without an orientation)"),
    (
        "v_meas",
        "m/s",
        "3D",
        "with `[sensors.v]` (default on MuJoCo): the base speed the controller read",
    ),
    (
        "v_enc",
        "m/s",
        "3D",
        "with `[sensors.v]`: the wheel encoders' speed, R (dtheta_r + dtheta_l) / 2",
    ),
    (
        "slip_flag",
        "-",
        "3D",
        "with `[sensors.v]`: 1 while the speed estimator ignores the encoders (slip)",
    ),
    (
        "traction_limited",
        "-",
        "3D",
        "with `[controller] traction_mu`: the wheels whose torque the traction cap limited (0-2)",
    ),
    (
        "n_est_r",
        "N",
        "3D",
        "with `[controller] traction_mu`: the right wheel's normal force assumed",
    ),
    (
        "n_est_l",
        "N",
        "3D",
        "with `[controller] traction_mu`: the left wheel's normal force assumed",
    ),
    ("payload_mass", "kg", "planar", "estimator: the payload mass the controller's model carries"),
    ("payload_estimate", "kg", "planar", "estimator: least-squares mass before the rate limit"),
    ("payload_offset", "m", "planar", "estimator: payload offset along the last link"),
    ("payload_var_mass", "kg^2", "planar", "estimator: variance of the mass"),
    ("payload_var_moment", "kg^2 m^2", "planar", "estimator: variance of the moment"),
    ("payload_converged", "-", "planar", "estimator: converged (1) or not (0)"),
    ("payload_residual", "N m", "planar", "estimator: largest prediction error of the update"),
    ("payload_resets", "-", "planar", "estimator: grasps and releases detected"),
    ("payload_rejected", "-", "planar", "estimator: estimates not applied"),
    ("payload_true", "kg", "planar", "the payload the plant carries (to compare with)"),
)
_UNITS = {name: unit for name, unit, _, _ in COLUMNS}
_INDEXED = re.compile(r"(\D+?)(\d+)")


def column_unit(name: str) -> str | None:
    """The unit of trajectory column ``name`` (:data:`COLUMNS`; ``q2`` is a ``q1..qn``),
    None for a column it does not list (e.g. a plugin estimator's)."""
    if name in _UNITS:
        return _UNITS[name]
    m = _INDEXED.fullmatch(name)
    return _UNITS.get(f"{m[1]}1..{m[1]}n") if m and m[2] != "0" else None


def column_units(names: Sequence[str]) -> dict[str, str | None]:
    """Column -> unit of a trajectory's columns (run.json's ``units``)."""
    return {name: column_unit(name) for name in names}


def package_versions() -> dict[str, str]:
    """Versions of Python and the packages a run depends on (numba's changes the timings)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for dist in ("twmm-wbc", "pin", "numpy", "numba", "qpsolvers", "osqp", "daqp", "meshcat"):
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:
            out[dist] = "not installed"
    return out


def write_reason(exc: OSError) -> str:
    """Why a write failed, for people: the system's text of the error number (``No space
    left on device``), else the error's own text."""
    if exc.errno:
        return os.strerror(exc.errno)
    return exc.strerror or str(exc)


def _git(root: Path, *args: str) -> str:
    """The output of ``git -C root args...`` (raises when git fails or is missing)."""
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                          timeout=10, check=True).stdout  # fmt: skip


@functools.cache
def git_commit() -> str | None:
    """The commit the package runs from: the HEAD of its git checkout, with ``-dirty`` when
    tracked files differ from it; None when it is not run from a checkout (an installed
    copy) or git is not there."""
    root = Path(__file__).resolve().parents[2]  # sim/run/ is twmm_wbc.sim.run: the checkout
    if not (root / ".git").exists() or not (root / "pyproject.toml").is_file():
        return None
    try:
        head = _git(root, "rev-parse", "HEAD").strip()
        dirty = _git(root, "status", "--porcelain", "--untracked-files=no").strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return f"{head}-dirty" if dirty else head


@contextlib.contextmanager
def writing(path: str | Path, always: bool = False) -> Iterator[None]:
    """Make an :class:`OSError` raised inside name ``path`` (when it names no file, or always).

    Args:
        path: the file being written.
        always: name ``path`` even when the error names another file (e.g. a temporary one).
    """
    try:
        yield
    except OSError as exc:
        if exc.filename is None or (always and exc.filename != str(path)):
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
        raise


class TrajectoryWriter:
    """Writes a trajectory CSV block by block: the header when opened, then the rows.

    A context manager; :meth:`write` is a sink of
    :func:`~twmm_wbc.sim.run.runner.run`.

    Args:
        path: the file to create.
        names: the column names, in the order of the blocks' columns.
    """

    def __init__(self, path: str | Path, names: Sequence[str]):
        self.path = Path(path)
        self.names = list(names)
        self.rows = 0
        with writing(self.path):
            self._file = open(self.path, "w", newline="")  # closed in close()
            try:
                csv.writer(self._file).writerow(self.names)
            except BaseException:
                self._file.close()
                raise

    def write(self, block: np.ndarray) -> None:
        """Append rows (an array rows x columns)."""
        if block.ndim != 2 or block.shape[1] != len(self.names):
            raise ValueError(f"expected rows of {len(self.names)} values, got {block.shape}")
        text = "".join(",".join(map(repr, row)) + "\r\n" for row in block.tolist())
        with writing(self.path):
            self._file.write(text)
        self.rows += len(block)

    def close(self) -> None:
        """Flush and close the file."""
        with writing(self.path):
            self._file.close()

    def __enter__(self) -> TrajectoryWriter:
        return self

    def __exit__(self, *exc) -> None:
        if exc[0] is None:
            self.close()
        else:  # the error that is on its way matters, not a second one closing the file
            with contextlib.suppress(OSError):
                self._file.close()


def write_csv(log: RunLog, path: Path) -> None:
    """Write a log's columns as a trajectory (header row, then one row per tick)."""
    names = list(log.columns)
    data = np.column_stack([np.asarray(log.columns[n], dtype=float) for n in names])
    with TrajectoryWriter(path, names) as w:
        w.write(data)


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a trajectory written by :func:`write_csv` back into columns."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    return {name: body[:, i] for i, name in enumerate(header)}


def _jsonable(obj):
    """``obj`` in JSON's types: NaN becomes None (null); +-inf the strings "inf", "-inf"."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        if math.isnan(v):
            return None
        return v if math.isfinite(v) else str(v)
    if isinstance(obj, (np.integer, int, bool, str)) or obj is None:
        return obj.item() if isinstance(obj, np.generic) else obj
    if hasattr(obj, "__dataclass_fields__"):
        return _jsonable({k: getattr(obj, k) for k in obj.__dataclass_fields__})
    return str(obj)


def json_text(obj) -> str:
    """``obj`` as indented JSON text: numbers as numbers, NaN as null, +-inf as "inf" /
    "-inf", dataclasses as objects (every JSON output of the project goes through here)."""
    return json.dumps(_jsonable(obj), indent=2)


def write_json(path: str | Path, info: dict) -> None:
    """Write ``info`` as run.json (indented; NaN as null), with the package versions and the
    git commit (:func:`git_commit`) added."""
    payload = dict(info)
    payload["versions"] = package_versions()
    payload["git_commit"] = git_commit()
    text = json_text(payload) + "\n"
    with writing(path), open(path, "w") as f:
        f.write(text)


def _mkdirs(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; the ones created, outermost first."""
    missing = []
    p = folder
    while not p.exists() and p != p.parent:
        missing.append(p)
        p = p.parent
    missing.reverse()
    for i, d in enumerate(missing):
        try:
            d.mkdir()
        except FileExistsError:
            continue
        except BaseException:
            _remove_dirs(missing[:i])
            raise
    return missing


def _remove_dirs(created: list[Path]) -> None:
    """Remove the folders :func:`_mkdirs` created, innermost first, if they are empty."""
    for d in reversed(created):
        with contextlib.suppress(OSError):
            d.rmdir()


def _normal_permissions(path: Path, mode: int = 0o777) -> None:
    """Give ``path`` the permissions a plain ``mkdir`` / ``open`` would (mkdtemp: 0o700)."""
    umask = os.umask(0)
    os.umask(umask)
    path.chmod(mode & ~umask)


#: How many numbered names (``<name>-2``, ``-3``, ...) a default output folder tries.
MAX_NUMBERED = 1000
#: The errors of a rename onto a name that is taken (a folder with files, a file).
_TAKEN = frozenset({errno.EEXIST, errno.ENOTEMPTY, errno.ENOTDIR, errno.EISDIR})


def numbered(path: Path, k: int) -> Path:
    """The ``k``-th name of a default output: ``path`` itself for 1, else ``<path>-<k>``."""
    return path if k == 1 else path.with_name(f"{path.name}-{k}")


def _all_taken(path: Path) -> FileExistsError:
    """The error when every numbered name of ``path`` is taken."""
    return FileExistsError(errno.EEXIST, f"{MAX_NUMBERED} numbered folders exist", str(path))


def free_name(path: Path) -> Path:
    """The first of ``path``, ``<path>-2``, ``<path>-3``, ... that does not exist (now).

    Raises:
        FileExistsError: the first :data:`MAX_NUMBERED` names are all taken.
    """
    for k in range(1, MAX_NUMBERED + 1):
        if not os.path.lexists(numbered(path, k)):
            return numbered(path, k)
    raise _all_taken(path)


def claim_folder(path: Path, next_free: bool = True) -> Path:
    """Create the folder ``path`` (and its missing parents) exclusively, or with
    ``next_free`` the first free one of ``path``, ``<path>-2``, ...: two processes starting
    together get two folders.

    Returns:
        The folder created.

    Raises:
        OSError: it cannot be created, or exists (and not ``next_free``); its ``filename``
            says where.
    """
    path = Path(path)
    with writing(path, always=True):
        _mkdirs(path.parent)
        for k in range(1, MAX_NUMBERED + 1 if next_free else 2):
            try:
                numbered(path, k).mkdir()
                return numbered(path, k)
            except FileExistsError:
                if not next_free:
                    raise
        raise _all_taken(path)


class Outputs:
    """The outputs of a run, staged beside their final places and renamed there at the end.

    A context manager: leaving it by an exception (KeyboardInterrupt included) before
    :meth:`commit` removes everything staged and the parent folders it created. Each output has
    a label (e.g. the command-line option that named it) for :meth:`describe`.
    """

    def __init__(self) -> None:
        self._staged: list[tuple[Path, Path, str]] = []  # (staged, final, label)
        self._labels: list[tuple[Path, str]] = []  # (final, label), also of failed stagings
        self._created: list[Path] = []
        self._committed: list[Path] = []
        self._numbered: dict[Path, Path] = {}  # staged folder -> the default name it was given
        self.done = False

    def folder(self, final: str | Path, label: str = "", next_free: bool = False) -> Path:
        """Stage a new folder ``final`` (it must not exist): returns the staging folder.

        Args:
            final: where the folder goes.
            label: its label in error messages (e.g. ``--out``).
            next_free: a default name: if ``final`` is taken, now or when committed (another
                run finished first), the folder takes the first free name of ``final-2``,
                ``final-3``, ... instead (:meth:`final_folder` says which).

        Raises:
            FileExistsError: ``final`` exists (and not ``next_free``).
            OSError: the staging folder cannot be made (its ``filename`` says where).
        """
        final = asked = Path(final)
        if next_free:
            final = free_name(asked)
        self._labels.append((final, label))
        if final.exists():
            raise FileExistsError(f"{final} exists already; give a new folder")
        with writing(final, always=True):
            self._created += _mkdirs(final.parent)
            tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
        self._staged.append((tmp, final, label))
        if next_free:
            self._numbered[tmp] = asked
        _normal_permissions(tmp)
        return tmp

    def final_folder(self, staged: Path) -> Path:
        """Where the staged folder ``staged`` goes (after :meth:`commit`: where it went)."""
        return next(final for tmp, final, _ in self._staged if tmp == staged)

    def file(self, final: str | Path, label: str = "") -> Path:
        """Stage a file ``final`` (replaced if it exists) in an existing folder: returns the
        staging file, created empty now (so a folder that cannot be written fails here)."""
        final = Path(final)
        self._labels.append((final, label))
        with writing(final, always=True):
            fd, name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp",
                                        dir=final.parent)  # fmt: skip
        os.close(fd)
        tmp = Path(name)
        self._staged.append((tmp, final, label))
        _normal_permissions(tmp, 0o666)
        return tmp

    def final_path(self, path: str | Path) -> tuple[Path, str] | None:
        """The final path and label of a staged path (or of a file in a staged folder)."""
        p = Path(path)
        for tmp, final, label in self._staged:
            if p.is_relative_to(tmp):
                return final / p.relative_to(tmp), label
        for final, label in self._labels:
            if p.is_relative_to(final):
                return p, label
        return None

    def describe(self, exc: OSError) -> str:
        """One line for a write error: ``<label>: cannot write <final path>: <reason>``."""
        reason = write_reason(exc)
        where = self.final_path(exc.filename) if exc.filename is not None else None
        if where is None:
            return f"cannot write {exc.filename or 'the outputs'}: {reason}"
        final, label = where
        return f"{label + ': ' if label else ''}cannot write {final}: {reason}"

    def commit(self) -> None:
        """Rename every staged output into place, in the order staged (a ``next_free`` folder
        onto the first free name). If one fails, those already renamed are removed again and
        the error is raised."""
        for i, (tmp, final, label) in enumerate(self._staged):
            if tmp in self._numbered:
                final = self._rename_free(tmp, self._numbered[tmp])
                self._staged[i] = (tmp, final, label)
            else:
                os.replace(tmp, final)
            self._committed.append(final)
        self.done = True

    @staticmethod
    def _rename_free(tmp: Path, asked: Path) -> Path:
        """Rename ``tmp`` onto the first of ``asked``, ``asked-2``, ... that is not taken
        (checked first; the rename itself never replaces a folder with files in it, so a run
        that took the name in between moves this one to the next); the name it took."""
        for k in range(1, MAX_NUMBERED + 1):
            target = numbered(asked, k)
            if os.path.lexists(target):
                continue
            try:
                os.rename(tmp, target)
                return target
            except OSError as exc:
                if exc.errno not in _TAKEN:
                    raise
        raise _all_taken(asked)

    def abort(self) -> None:
        """Remove what was staged (or committed by a failed :meth:`commit`) and the folders
        created for it."""
        for tmp, final, _ in self._staged:
            target = final if final in self._committed else tmp
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    target.unlink()
        _remove_dirs(self._created)
        self._staged, self._created, self._committed = [], [], []

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None or not self.done:
            self.abort()
