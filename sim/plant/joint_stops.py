# Long file: one algorithm, the exact inelastic stop, shared by both plants.
"""Hard stops at the arm's joint limits, and the step checks, shared by both plants.

The model is an **exact inelastic stop**. A joint that reaches its limit within a step stops
there: the time it reaches it is found within the RK4 sub-step (a cubic Hermite of the joint's
angle and rate at the sub-step's ends), the state is integrated to that time, and the joint's
rate into the stop is removed by a plastic impulse in the mass-matrix metric, which keeps the
generalized momentum of the other directions:

    dv = -M^-1 E (E^T M^-1 E)^-1 E^T v,

E the unit columns of the joints at a stop (several at once solve the small system; a joint
the impulse would have to pull off its stop is dropped). While the applied forces press a joint
into its stop it is held there: its acceleration is constrained to zero by a constraint torque
(Gauss's principle, ``a = a_free + M^-1 E lambda``, ``E^T a = 0``), which does no work; it
leaves the stop at the first sub-step where lambda would have to pull. Energy is then lost only
at an impact, by ``1/2 (E^T v)^T (E^T M^-1 E)^-1 (E^T v)``, and kept while a joint is held.

``M^-1`` is never formed: the dynamics' acceleration is affine in the generalized torque, so
its response to a unit torque on joint k, ``a(tau + e_k) - a(tau)``, is the column ``M^-1 e_k``
of whatever the dynamics are (the planar rolling model, the planar model with the rolling
constraint force, the 3D model on the admissible velocities: the constraint projection is in
the response). This path is slower (one more evaluation of the dynamics per held joint and
stage, in Python); the plants take it only when a joint is at a stop or crossed one in the
step, and otherwise keep their fast paths (:func:`check_step`, run in the last stage of their
RK4 step, says which).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from twmm_wbc.compiled.jit import kernel
from twmm_wbc.errors import PlantError, TwmmInputError

#: ``rate(p, w) -> dp``: the rate of the positions ``p`` at the rates ``w`` (a new array).
Rate = Callable[[np.ndarray, np.ndarray], np.ndarray]
#: ``accel(p, w, tau, t) -> a``: the dynamics; may write into ``tau`` and return a buffer.
Accel = Callable[[np.ndarray, np.ndarray, np.ndarray, float], np.ndarray]

#: Separation rate [rad/s] below which a joint on its stop counts as resting on it: an impact
#: keeps it there rather than let it part this slowly. Two joints pressed into their stops
#: otherwise trade ever smaller impacts (each parts the other, which comes back; the rates
#: shrink ~8x a round); at 1e-3 rad/s the kinetic energy left in such a parting is ~1e-7 J.
V_SEP = 1e-3

#: Codes of :func:`check_step`.
STEP_OK, STEP_CROSSED, STEP_TOO_FAST = 0, 1, 2


@kernel
def check_step(p, w, table):
    """The checks after a step, in one call (also inside the planar RK4's last stage).

    Args:
        p, w: the positions and rates after the step.
        table: :attr:`JointStops.table`: row 0 ``(n_stops, n_rates, rate_limit)``; rows 1-3
            the ``n_stops`` positions with stops (their indices in p, as floats) and their
            lower and upper limits; rows 4-5 the ``n_rates`` rates bounded (indices in w) and
            their scales (1 for an angle's rate, 1 / R for the axle's); ``rate_limit`` the
            largest scaled rate allowed [rad/s].

    Returns:
        ``STEP_TOO_FAST`` (a scaled rate beyond the limit, or not finite), else
        ``STEP_CROSSED`` (a position beyond its limits), else ``STEP_OK``.
    """
    limit = table[0, 2]
    for k in range(int(table[0, 1])):
        r = abs(w[int(table[4, k])]) * table[5, k]
        if not r <= limit:
            return 2
    for k in range(int(table[0, 0])):
        x = p[int(table[1, k])]
        if x < table[2, k] or x > table[3, k]:
            return 1
    return 0


#: The resolution rule of :func:`rate_limit`: a step may end with a rate at which one of its
#: own sub-steps would turn this many times ``max_step_angle`` (1 rad at the default 0.05).
RESOLVE = 20.0


def rate_limit(dt: float, max_step_angle: float | None, max_substeps: int | None,
               n_sub: int = 1) -> float:  # fmt: skip
    """The largest rate a step of ``n_sub`` sub-steps may end with [rad/s].

    Two rules, from the sub-step rule (``max_step_angle`` per sub-step): the next step must
    be able to integrate it (at most ``max_substeps`` sub-steps), and this step must have
    resolved it (a rate at which its own sub-steps turn more than ``RESOLVE`` x
    ``max_step_angle`` grew ~20x within the step, which only torques far beyond any motor's
    do: the RK4 step did not follow that motion). A legitimate run, whose rates change little
    within a step, is far from both.

    Args:
        dt: the step [s]; max_step_angle: [rad], None: no bound (inf); max_substeps: None: no
            cap; n_sub: the sub-steps the step took.
    """
    if max_step_angle is None:
        return math.inf
    resolved = RESOLVE * max_step_angle * n_sub / dt
    if max_substeps is None:
        return resolved
    return min(resolved, max_substeps * max_step_angle / dt)


def finite_fields(where: str, fields: dict[str, float | np.ndarray]) -> None:
    """Raise if any field of a state is not finite, naming it.

    Args:
        where: the state's name in the message (``"state"``).
        fields: each field's name and value (scalars or arrays).

    Raises:
        TwmmInputError: the first non-finite field (an array's entry by index).
    """
    for name, value in fields.items():
        arr = np.asarray(value, dtype=float).reshape(-1)
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            at = f"{name}[{bad[0]}]" if np.ndim(value) else name
            raise TwmmInputError(f"{where}.{at} = {arr[bad[0]]}: must be a finite number")


def reset_state3d(state, n_arm: int):
    """The state a plant's ``reset`` is given, as a checked :class:`~twmm_wbc.robot.state.State`
    (None: all zero; a dict: by the names of docs/conventions.md §9), however it was built
    (``State.trusted`` included).

    Raises:
        TwmmInputError: not a state, the wrong number of arm joints, or a field not finite;
            the message names the field.
    """
    from twmm_wbc.robot.state import State

    if state is None:
        state = State(q=np.zeros(n_arm), dq=np.zeros(n_arm))
    elif isinstance(state, dict):
        state = State.from_dict(state, n_arm)
    elif not isinstance(state, State):
        raise TwmmInputError(f"state: expected a State or dict, got {type(state)}")
    if state.n_arm != n_arm:
        raise TwmmInputError(f"state.q: the robot has {n_arm} arm joints, got {state.n_arm}")
    if np.shape(state.dq) != (n_arm,):
        raise TwmmInputError(f"state.dq: the robot has {n_arm} arm joints, got shape "
                             f"{np.shape(state.dq)}")  # fmt: skip
    names = ("x", "y", "psi", "q0", "theta_r", "theta_l", "q", "v", "dpsi", "dq0", "dq")
    finite_fields("state", {k: getattr(state, k) for k in names})
    return state


def check_posture(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, names: list[str],
                  where: str = "state.q") -> None:  # fmt: skip
    """Refuse arm angles ``q`` outside [``lower``, ``upper``] [rad] (joint ``names``).

    Raises:
        TwmmInputError: the first joint outside, with its value, limits and name.
    """
    for k, x in enumerate(np.asarray(q, dtype=float)):
        lo, hi = lower[k], upper[k]
        if not lo <= x <= hi:
            raise TwmmInputError(
                f"{where}[{k}] = {x:.6g} rad is outside the joint limits [{lo:.6g}, "
                f"{hi:.6g}] rad of joint {k + 1} ({names[k]!r}); the plant's hard "
                "stops need a posture within them (joint_stops=False turns the stops off)"
            )


@dataclass
class StopStep:
    """What :meth:`JointStops.advance` did.

    Attributes:
        t: the time at the end [s].
        held: the joints (indices into the arm) at a stop at the end.
        p0, w0, a0: the state the integration started from (after an impact at the step's
            start) and its acceleration.
        lam0: the stop torques at that state, one per arm joint [N m] (zero where free).
    """

    t: float
    held: tuple[int, ...]
    p0: np.ndarray
    w0: np.ndarray
    a0: np.ndarray
    lam0: np.ndarray


class JointStops:
    """The hard stops of the arm joints of one plant.

    Args:
        lower, upper: the limits [rad], one per arm joint.
        pos_idx: each arm joint's index in the plant's positions ``p``.
        rate_idx: each arm joint's index in its rates ``w`` (its angle's rate).
        names: each arm joint's name, for messages.
        bounded: the rates the step check bounds, with their scales (``(indices, scales)``).
        enabled: the stops act (else only the rate check and the finite check of reset).

    Attributes:
        table: the :func:`check_step` table (its rate limit set by :meth:`set_rate_limit`).
    """

    def __init__(self, lower: np.ndarray, upper: np.ndarray, pos_idx: np.ndarray,
                 rate_idx: np.ndarray, names: Sequence[str],
                 bounded: tuple[np.ndarray, np.ndarray], enabled: bool = True):  # fmt: skip
        self.lower = np.asarray(lower, dtype=float).copy()
        self.upper = np.asarray(upper, dtype=float).copy()
        self.pos_idx = np.asarray(pos_idx, dtype=np.int64)
        self.rate_idx = np.asarray(rate_idx, dtype=np.int64)
        self.names = list(names)
        self.enabled = bool(enabled)
        b_idx, b_scale = (np.asarray(a) for a in bounded)
        n_s = self.pos_idx.size if self.enabled else 0
        self.table = np.zeros((6, max(3, self.pos_idx.size, b_idx.size)))
        self.table[0, :3] = (n_s, b_idx.size, math.inf)
        for row, values in enumerate((self.pos_idx, self.lower, self.upper, b_idx, b_scale)):
            self.table[1 + row, : values.size] = values

    def set_rate_limit(self, limit: float) -> None:
        """The largest scaled rate the step check allows [rad/s] (:func:`rate_limit`)."""
        self.table[0, 2] = limit

    # ------------------------------------------------------------------ checks
    def check_posture(self, q: np.ndarray, where: str = "state.q") -> None:
        """Refuse arm angles outside the limits (when the stops are on).

        Raises:
            TwmmInputError: the first joint outside, with its value, limits and name.
        """
        if self.enabled:
            check_posture(q, self.lower, self.upper, self.names, where)

    def at_stop(self, p: np.ndarray) -> tuple[int, ...]:
        """The arm joints exactly at a limit in the positions ``p`` (the stops leave a joint
        they hold exactly there)."""
        if not self.enabled:
            return ()
        q = p[self.pos_idx]
        return tuple(int(k) for k in np.flatnonzero((q <= self.lower) | (q >= self.upper)))

    def verdict(self, p: np.ndarray, w: np.ndarray, code: int, dt: float,
                rk4) -> tuple[int, PlantError | None]:  # fmt: skip
        """The :func:`check_step` code of a step again with its own rate limit, and the error
        of a step too fast.

        The plants check every step against the limit of one sub-step (the usual step, and
        the least limit); a step that took more sub-steps and exceeds it is checked again
        here against its own.

        Args:
            p, w: the state after the step; code: the first check's code; dt: the step [s];
                rk4: the plant's integrator (its ``max_step_angle``, ``max_substeps``,
                ``last_substeps`` and ``names``).

        Returns:
            The code, and for ``STEP_TOO_FAST`` the error to raise (else None).
        """
        msa, cap, n_sub = rk4.max_step_angle, rk4.max_substeps, rk4.last_substeps
        limit = rate_limit(dt, msa, cap, n_sub)
        if code == STEP_TOO_FAST and n_sub > 1:
            table = self.table.copy()
            table[0, 2] = limit
            code = check_step(p, w, table)
        if code != STEP_TOO_FAST:
            return code, None
        return code, self.too_fast(w, limit, rk4.names, dt)

    def too_fast(self, w: np.ndarray, limit: float, names: Sequence[str],
                 dt: float) -> PlantError:  # fmt: skip
        """The error of a step that ended with a rate beyond ``limit``, naming the fastest.

        Args:
            w: the rates after the step; limit: :func:`rate_limit` [rad/s]; names: a name per
                rate; dt: the step [s].
        """
        n_r = int(self.table[0, 1])
        b_idx, scale = self.table[4, :n_r].astype(np.int64), self.table[5, :n_r]
        with np.errstate(invalid="ignore", over="ignore"):
            scaled = np.abs(w[b_idx]) * scale
        scaled[~np.isfinite(scaled)] = np.inf
        k = int(np.argmax(scaled))
        what = "turns at" if scale[k] == 1.0 else "rolls its wheels at"
        return PlantError(
            f"{names[int(b_idx[k])]} {what} {scaled[k]:.3g} rad/s after this {dt:g} s step, "
            f"beyond the {limit:.3g} rad/s the sub-step rule allows (the next step's "
            "max_substeps x max_step_angle / dt, and RESOLVE = 20 x max_step_angle per sub-step "
            "of this one): the result is not physical; the state is left as it was before "
            "the step"
        )

    # ------------------------------------------------------------------ the stopped step
    def step(self, p: np.ndarray, w: np.ndarray, rate: Rate, accel: Accel,
             tau_of: Callable[[np.ndarray], np.ndarray], t: float, dt: float,
             rk4) -> StopStep:  # fmt: skip
        """A plant's step with the stops acting: :meth:`advance` in the sub-steps of the
        plant's rule, then the checks of the fast path's step.

        Args:
            p, w, rate, accel, tau_of, t, dt: as :meth:`advance`; rk4: the plant's integrator
                (its sub-step rule; told the state moved).

        Raises:
            PlantError: the sub-steps needed are too many, or the state it ends with is not
                finite or too fast (:meth:`verdict`); ``(p, w)`` are then put back.
        """
        p0, w0 = p.copy(), w.copy()
        n_sub = rk4.plan(dt)
        rk4.last_substeps = n_sub
        try:
            res = self.advance(p, w, rate, accel, tau_of, t, dt, n_sub)
            code = check_step(p, w, self.table)
            _, err = self.verdict(p, w, code, dt, rk4)
            if err is not None:
                raise err
            if not np.isfinite(p).all():
                raise PlantError(f"the state is not finite after a {dt:g} s step at a stop")
        except PlantError:
            p[:], w[:] = p0, w0
            rk4.moved()
            raise
        rk4.moved()
        return res

    def advance(self, p: np.ndarray, w: np.ndarray, rate: Rate, accel: Accel,
                tau_of: Callable[[np.ndarray], np.ndarray], t: float, dt: float,
                n_sub: int) -> StopStep:  # fmt: skip
        """Integrate ``(p, w)`` in place over ``dt`` [s] from ``t`` with the stops acting.

        RK4 in ``n_sub`` sub-steps (as the plant's own), cut at each impact.

        Args:
            p, w: the positions and rates (in place), within the limits.
            rate: :data:`Rate`; accel: :data:`Accel`; tau_of: the generalized torque at the
                rates w (the held torque plus friction).
            t: the time at the start [s]; dt: the step [s]; n_sub: the sub-steps.

        Raises:
            PlantError: the impacts do not come to an end within the step.
        """
        ri = self.rate_idx
        self._accel_fn = accel
        held = self._impact(p, w, t, self._touching(p, w), tau_of)
        held = self._settle(p, w, t, held, tau_of)
        a0, lam0 = self._accel(p, w, t, held, tau_of)
        start = (p.copy(), w.copy(), a0.copy(), np.zeros(ri.size))
        start[3][list(held)] = lam0
        t_end, h_nom = t + dt, dt / n_sub
        budget = 8 * n_sub + 32 * ri.size + 32  # impacts and sub-steps
        while t_end - t > 1e-12 * dt:
            budget -= 1
            if budget < 0:
                raise PlantError(f"the joint stops did not settle within the step from t = {t:g} s")
            h = min(h_nom, t_end - t)
            p1, w1 = self._rk4(p, w, h, t, held, rate, tau_of)
            crossing = self._first_crossing(p, w, p1, w1, h, held)
            if crossing is None:
                p[:], w[:] = p1, w1
                t += h
                held = self._settle(p, w, t, held, tau_of)
                continue
            s, k = crossing
            if s > 0.0:
                p[:], w[:] = self._rk4(p, w, s * h, t, held, rate, tau_of)
                t += s * h
            # on the stop (the root leaves it a rounding short of it)
            p[self.pos_idx[k]] = (
                self.upper[k] if p1[self.pos_idx[k]] > self.upper[k] else self.lower[k]
            )
            new = self._touching(p, w, clamp=True)
            held = self._impact(p, w, t, tuple(sorted(set(held) | set(new))), tau_of)
        return StopStep(t_end, self.at_stop(p), *start)

    def _side(self, p: np.ndarray, k: int) -> float:
        """+1 if joint k is at (or beyond) its upper limit, -1 at its lower, 0 inside."""
        x = p[self.pos_idx[k]]
        return 1.0 if x >= self.upper[k] else -1.0 if x <= self.lower[k] else 0.0

    def _touching(self, p: np.ndarray, w: np.ndarray, clamp: bool = False) -> tuple[int, ...]:
        """The joints at (or beyond) a limit not moving away from it; ``clamp`` puts every
        joint beyond a limit back on it."""
        out = []
        for k in range(self.pos_idx.size):
            side = self._side(p, k)
            if side == 0.0:
                continue
            if clamp:
                p[self.pos_idx[k]] = self.upper[k] if side > 0 else self.lower[k]
            if side * w[self.rate_idx[k]] >= -V_SEP:
                out.append(k)
        return tuple(out)

    def _responses(self, p: np.ndarray, w: np.ndarray, t: float, joints: Sequence[int],
                   tau_of: Callable) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The free acceleration and its response to a unit torque on each of ``joints``
        (columns: ``M^-1 e_k`` of the dynamics)."""
        tau = tau_of(w)
        a = np.array(self._call(p, w, tau, t))
        R = np.empty((w.size, len(joints)))
        for col, k in enumerate(joints):
            tk = tau.copy()
            tk[self.rate_idx[k]] += 1.0
            R[:, col] = self._call(p, w, tk, t) - a
        return a, R

    def _call(self, p: np.ndarray, w: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
        """The dynamics' acceleration as a new array (on a copy of ``tau``, which it may
        write)."""
        return np.array(self._accel_fn(p, w, tau.copy(), t))

    def _solve_signed(self, p: np.ndarray, R: np.ndarray, rhs: np.ndarray, joints: list[int],
                      tol: float = 0.0) -> tuple[list[int], np.ndarray, list[int]]:  # fmt: skip
        """Solve ``E^T R x = rhs`` over ``joints``, dropping the joint whose x would pull off
        its stop (the worst first) until none does: one whose pull, in the units of rhs
        (``x_k e_k^T R e_k``), is above ``tol``.

        Returns:
            The joints kept, their x, and their columns in R (and entries in rhs).
        """
        cols = list(range(len(joints)))
        while cols:
            rows = self.rate_idx[[joints[c] for c in cols]]
            G = R[np.ix_(rows, cols)]
            x = np.linalg.solve(G, rhs[cols])
            pull = np.array([self._side(p, joints[c]) for c in cols]) * x * np.diag(G)
            worst = int(np.argmax(pull))
            if pull[worst] <= tol:
                return [joints[c] for c in cols], x, cols
            del cols[worst]
        return [], np.zeros(0), cols

    def _impact(self, p: np.ndarray, w: np.ndarray, t: float, joints: tuple[int, ...],
                tau_of: Callable) -> tuple[int, ...]:  # fmt: skip
        """The plastic impulse that stops ``joints`` (in place on w); returns those held."""
        if not joints:
            return ()
        _, R = self._responses(p, w, t, joints, tau_of)
        rhs = -w[self.rate_idx[list(joints)]]
        kept, x, cols = self._solve_signed(p, R, rhs, list(joints), V_SEP)
        if kept:
            w += R[:, cols] @ x
            w[self.rate_idx[kept]] = 0.0
        return tuple(kept)

    def _settle(self, p: np.ndarray, w: np.ndarray, t: float, held: tuple[int, ...],
                tau_of: Callable) -> tuple[int, ...]:  # fmt: skip
        """The held joints whose stop still pushes (the others leave it now)."""
        if not held:
            return ()
        a, R = self._responses(p, w, t, held, tau_of)
        kept, _, _ = self._solve_signed(p, R, -a[self.rate_idx[list(held)]], list(held))
        return tuple(kept)

    def _accel(self, p: np.ndarray, w: np.ndarray, t: float, held: tuple[int, ...],
               tau_of: Callable) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """The acceleration with ``held`` at rest on their stops, and their stop torques."""
        a, R = self._responses(p, w, t, held, tau_of)
        if not held:
            return a, np.zeros(0)
        rows = self.rate_idx[list(held)]
        lam = np.linalg.solve(R[rows, :], -a[rows])
        a += R @ lam
        a[rows] = 0.0
        return a, lam

    def _rk4(self, p: np.ndarray, w: np.ndarray, h: float, t: float, held: tuple[int, ...],
             rate: Rate, tau_of: Callable) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """One RK4 step of length h [s] with ``held`` on their stops; returns the new state."""
        k1p, (k1w, _) = rate(p, w), self._accel(p, w, t, held, tau_of)
        p2, w2 = p + 0.5 * h * k1p, w + 0.5 * h * k1w
        k2p, (k2w, _) = rate(p2, w2), self._accel(p2, w2, t + 0.5 * h, held, tau_of)
        p3, w3 = p + 0.5 * h * k2p, w + 0.5 * h * k2w
        k3p, (k3w, _) = rate(p3, w3), self._accel(p3, w3, t + 0.5 * h, held, tau_of)
        p4, w4 = p + h * k3p, w + h * k3w
        k4p, (k4w, _) = rate(p4, w4), self._accel(p4, w4, t + h, held, tau_of)
        p1 = p + h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p)
        w1 = w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
        for k in held:  # exactly on the stop, at rest
            p1[self.pos_idx[k]] = p[self.pos_idx[k]]
            w1[self.rate_idx[k]] = 0.0
        return p1, w1

    def _first_crossing(self, p: np.ndarray, w: np.ndarray, p1: np.ndarray, w1: np.ndarray,
                        h: float, held: tuple[int, ...]) -> tuple[float, int] | None:  # fmt: skip
        """The earliest fraction of the sub-step at which a free joint reaches a limit (a
        cubic Hermite of its angle and rate at both ends) and that joint, or None if none goes
        beyond."""
        first = None
        for k in range(self.pos_idx.size):
            if k in held:
                continue
            x1 = p1[self.pos_idx[k]]
            if self.lower[k] <= x1 <= self.upper[k]:
                continue
            lim = self.upper[k] if x1 > self.upper[k] else self.lower[k]
            s = _hermite_root(p[self.pos_idx[k]] - lim, x1 - lim, h * w[self.rate_idx[k]],
                              h * w1[self.rate_idx[k]])  # fmt: skip
            if first is None or s < first[0]:
                first = (s, k)
        return first


def _hermite_root(f0: float, f1: float, d0: float, d1: float) -> float:
    """The first time in [0, 1] the cubic Hermite with values f0, f1 and slopes d0, d1 at 0
    and 1 goes from f0's side (or 0) to f1's; f1 != 0.

    The first of 32 even intervals where it does is found, then bisected: a joint that starts
    on its stop moving away but is pulled back (f0 = 0, d0 the other way) gets the time it
    comes back, not 0.
    """
    beyond = 1.0 if f1 > 0.0 else -1.0

    def out(s: float) -> bool:
        s2, s3 = s * s, s * s * s
        f = ((2 * s3 - 3 * s2 + 1) * f0 + (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * f1
             + (s3 - s2) * d1)  # fmt: skip
        return beyond * f > 0.0

    lo, hi = 0.0, 1.0
    for i in range(1, 33):
        if out(i / 32):
            lo, hi = (i - 1) / 32, i / 32
            break
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if out(mid):
            hi = mid
        else:
            lo = mid
    return lo
