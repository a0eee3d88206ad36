"""Disturbance observers (eq. 45) that make a joint acceleration-controlled.

A DOB with nominal inertia ``Mn`` and cut-off ``g`` outputs ``tau = Mn a_ref + d_hat`` with
``d_hat = g / (s + g) (tau - Mn a)``. Discretisation at sample time dt: the acceleration is the
backward difference of the measured rate, ``(v_k - v_{k-1}) / dt`` (the same pseudo-derivative
the velocity form ``g/(s+g) (tau + Mn g v) - Mn g v`` realises), and the low-pass filter is the
exact ZOH one, ``d_k = e^{-g dt} d_{k-1} + (1 - e^{-g dt}) (tau_{k-1} - Mn a_k)``. Unlike a
naive discretisation of the velocity form, this has no bias while the joint accelerates.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled.jit import kernel
from ..compiled.packed import KeptArrays, kept_arrays
from ..validation import as_vector, positive, positive_vector

#: Rows of a DOB's state array (one column per channel): the filter constants, the nominal
#: inertia, the estimate, the last applied torque, the last rate, and a started flag.
ALPHA, BETA, GAIN, NOMINAL, D_HAT, TAU_PREV, V_LAST, STARTED = range(8)


@kernel
def dob_update(S, v):
    """One observer update of the state ``S`` in place (eq. 45, exact ZOH low-pass on the
    backward difference): ``d_k = alpha d_{k-1} + beta tau_{k-1} - gain (v_k - v_{k-1})``,
    then ``v_last = v``. At the first rate seen only ``v_last`` is set."""
    started = S[STARTED, 0] != 0.0
    for i in range(S.shape[1]):
        if started:
            S[D_HAT, i] = (S[ALPHA, i] * S[D_HAT, i] + S[BETA, i] * S[TAU_PREV, i]
                           - S[GAIN, i] * (v[i] - S[V_LAST, i]))  # fmt: skip
        S[V_LAST, i] = v[i]
        S[STARTED, i] = 1.0


@kernel
def dob_command(S, v, a_ref, out):
    """Update the estimate with the rate ``v``, then ``out = Mn a_ref + d_hat``."""
    dob_update(S, v)
    for i in range(S.shape[1]):
        out[i] = S[NOMINAL, i] * a_ref[i] + S[D_HAT, i]


@kernel(inline=True)
def wheel_torques(R, tread, dv, dw, dth_r, dth_l, limit, S, feedback):
    """The wheel DOB of eq. 5-6 in one call: channel references and rates, the two DOBs
    (state ``S``, channels common and differential), the split into per-wheel torques clipped
    at +-limit and, with ``feedback``, the clipped torques fed back as the applied ones.
    Returns (tau_r, tau_l) [N m]."""
    v = np.empty(2)
    v[0] = 0.5 * (dth_r + dth_l)  # eq. 6: common and half-differential wheel rates
    v[1] = 0.5 * (dth_r - dth_l)
    dob_update(S, v)
    common = S[NOMINAL, 0] * dv / R + S[D_HAT, 0]
    diff = S[NOMINAL, 1] * tread * dw / (2.0 * R) + S[D_HAT, 1]
    tr = min(limit, max(-limit, 0.5 * (common + diff)))
    tl = min(limit, max(-limit, 0.5 * (common - diff)))
    if feedback:
        S[TAU_PREV, 0] = tr + tl
        S[TAU_PREV, 1] = tr - tl
    return tr, tl


class DisturbanceObserver(KeptArrays):
    """Vector DOB, one independent channel per coordinate.

    Args:
        nominal: nominal inertia per channel [kg m^2] (or [kg] for a translational channel).
        cutoff: low-pass cut-off per channel (or one for all) [rad/s].
        dt: sample time [s].

    The whole state lives in one array, ``state`` (rows :data:`ALPHA` .. :data:`STARTED`), which
    the compiled kernels update in place; ``nominal``, ``d_hat`` and the rest are views of it.
    """

    #: the arrays a compiled tick keeps in its buffer
    # (:class:`~twmm_wbc.compiled.packed.KeptArrays`)
    KEPT = kept_arrays(state="state")

    def __init__(self, nominal, cutoff, dt: float):
        nominal = positive_vector("nominal", np.atleast_1d(nominal))
        n = nominal.shape[0]
        cut = np.broadcast_to(np.atleast_1d(np.asarray(cutoff, dtype=float)), (n,)).copy()
        self.cutoff = positive_vector("cutoff", cut, n)
        self.dt = positive("dt", dt)
        self.n = n
        self.bind_state(np.zeros((8, n)))
        self._alpha[:] = np.exp(-self.cutoff * self.dt)
        # d_k = alpha d_{k-1} + (1 - alpha) tau_{k-1} - (1 - alpha) Mn (v_k - v_{k-1}) / dt
        self._beta[:] = 1.0 - self._alpha
        self.set_nominal(nominal)
        self.reset()

    def bind_state(self, S: np.ndarray) -> None:
        """Keep the state in the (8, n) array ``S`` (e.g. a view of a caller's packed buffer,
        holding the current state): ``state`` and its views."""
        self.state = S
        self._alpha, self._beta, self._gain = S[ALPHA], S[BETA], S[GAIN]
        #: nominal inertia per channel (a view of ``state``)
        self.nominal = S[NOMINAL]
        #: the current disturbance estimate [N m] (or [N]); updated in place every tick
        self.d_hat = S[D_HAT]
        self._tau_prev, self._v_last = S[TAU_PREV], S[V_LAST]

    def _bound(self) -> None:
        self.bind_state(self.state)

    def set_nominal(self, nominal) -> None:
        """Change the nominal inertia per channel [kg m^2] (e.g. at a new posture), in place:
        every array view of ``nominal`` sees the new values."""
        self.nominal[:] = positive_vector("nominal", np.atleast_1d(nominal), self.n)
        self._gain[:] = self._beta * self.nominal / self.dt

    def reset(self, v=None, d_hat=None) -> None:
        """Start with rate ``v`` and a disturbance estimate ``d_hat`` (default zeros)."""
        self._v_last[:] = 0.0 if v is None else as_vector("v", v, self.n)
        self.d_hat[:] = 0.0 if d_hat is None else as_vector("d_hat", d_hat, self.n)
        self._tau_prev[:] = self.d_hat
        self.state[STARTED] = 0.0

    @property
    def started(self) -> bool:
        """Whether the observer has seen a rate since its reset."""
        return bool(self.state[STARTED, 0])

    def _vec(self, name: str, x) -> np.ndarray:
        # the kernels index without bounds checks: a type check here, the full one on failure
        if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (self.n,):
            return x
        return as_vector(name, x, self.n)

    def estimate(self, v: np.ndarray) -> np.ndarray:
        """Update with the measured rate ``v`` [rad/s]; return (a copy of) the estimate."""
        dob_update(self.state, self._vec("v", v))
        return self.d_hat.copy()

    def command(self, a_ref: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque ``Mn a_ref + d_hat`` for the acceleration reference ``a_ref`` [rad/s^2] at
        the measured rate ``v`` [rad/s]; a new array."""
        out = np.empty(self.n)
        dob_command(self.state, self._vec("v", v), self._vec("a_ref", a_ref), out)
        return out

    def applied(self, tau: np.ndarray) -> None:
        """Tell the observer the torque actually applied (after saturation) this tick."""
        self._tau_prev[:] = self._vec("tau", tau)


@kernel(inline=True)
def joint_torques(S, dq, ddq_arm, tau_ff, effort, out):
    """Joint-space DOB torque (eq. 45, state ``S``) plus a feed-forward, clipped at the effort
    limits: ``out = clip(Mn ddq_arm + d_hat + tau_ff)``; the DOB is told ``out - tau_ff``."""
    dob_update(S, dq)
    for i in range(out.shape[0]):
        t = S[NOMINAL, i] * ddq_arm[i] + S[D_HAT, i] + tau_ff[i]
        lim = effort[i]
        t = lim if t > lim else (-lim if t < -lim else t)
        out[i] = t
        S[TAU_PREV, i] = t - tau_ff[i]


class JointDOB(DisturbanceObserver):
    """Acceleration control of the arm joints by a diagonal DOB (eq. 45), torques clipped.

    Args:
        nominal: nominal inertia per joint [kg m^2] (the controller takes the diagonal of the
            arm's block of the reduced inertia matrix); cutoff [rad/s] (Table 4: 80);
        effort: torque limit per joint [N m]; dt: sample time [s].
    """

    KEPT = kept_arrays(effort="effort", state="state")

    def __init__(self, nominal, cutoff, effort, dt: float):
        super().__init__(nominal, cutoff, dt)
        self.effort = positive_vector("effort", np.atleast_1d(effort), self.n)

    def torques(self, dq: np.ndarray, ddq_arm: np.ndarray, tau_ff: np.ndarray,
                out: np.ndarray) -> np.ndarray:  # fmt: skip
        """``out = clip(Mn ddq_arm + d_hat + tau_ff)`` [N m] after updating the estimate with
        the measured rates ``dq`` [rad/s]; the clipped torque less the feed-forward is fed back
        as the applied one (no wind-up at the limits). One compiled call."""
        joint_torques(self.state, dq, ddq_arm, tau_ff, self.effort, out)
        return out


class WheelDOB:
    """Wheel acceleration control by DOB in translational and rotational motion (eq. 5-6).

    References ``(dv, dw)`` [m/s^2, rad/s^2] are mapped to per-wheel accelerations by eq. 6;
    the translational channel (common-mode wheel rotation) and the rotational channel
    (differential) each have their own DOB, and the result is split into right/left torques.

    Args:
        R: wheel radius [m]; tread: W [m].
        nominal_translational: inertia the common-mode wheel rotation feels [kg m^2], taken from
            the model (see :func:`wheel_nominal_inertia`), not the paper's (M + m0 + m_d) R^2.
        nominal_rotational: inertia of the differential wheel motion [kg m^2].
        cutoff_translational, cutoff_rotational: [rad/s] (Table 4: 400, 400).
        dt: sample time [s].
    """

    def __init__(
        self,
        R: float,
        tread: float,
        nominal_translational: float,
        nominal_rotational: float,
        cutoff_translational: float = 400.0,
        cutoff_rotational: float = 400.0,
        dt: float = 1e-3,
    ):
        self.R = positive("R", R)
        self.tread = positive("tread", tread)
        self.dob = DisturbanceObserver(
            [
                positive("nominal_translational", nominal_translational),
                positive("nominal_rotational", nominal_rotational),
            ],
            [
                positive("cutoff_translational", cutoff_translational),
                positive("cutoff_rotational", cutoff_rotational),
            ],
            dt,
        )

    def reset(self, dtheta_common: float = 0.0, dtheta_diff: float = 0.0) -> None:
        """Reset with the wheels' common and differential rates [rad/s]."""
        self.dob.reset([dtheta_common, dtheta_diff])

    def torques(self, dv: float, dw: float, dtheta_r: float, dtheta_l: float) -> np.ndarray:
        """Per-wheel torques ``[tau_r, tau_l]`` [N m] for the references (dv, dw).

        The channel coordinates are the common wheel rotation (q_r + q_l)/2, with acceleration
        dv / R, and the half difference (q_r - q_l)/2, with acceleration W dw / (2 R) (eq. 6).
        """
        return np.array(wheel_torques(self.R, self.tread, dv, dw, dtheta_r, dtheta_l, math.inf,
                                      self.dob.state, False))  # fmt: skip

    def clipped_torques(
        self, dv: float, dw: float, dtheta_r: float, dtheta_l: float, limit: float
    ) -> tuple[float, float]:
        """:meth:`torques` clipped at +-limit [N m] per wheel, with the clipped torques fed
        back as by :meth:`applied`; one compiled call (the controller's hot path)."""
        return wheel_torques(self.R, self.tread, dv, dw, dtheta_r, dtheta_l, limit,
                             self.dob.state, True)  # fmt: skip

    def applied(self, tau_r: float, tau_l: float) -> None:
        """Feed back the torques actually applied [N m]."""
        prev = self.dob._tau_prev  # (common, differential) torque
        prev[0] = tau_r + tau_l
        prev[1] = tau_r - tau_l


def wheel_nominal_inertia(M: np.ndarray) -> tuple[float, float]:
    """Effective inertia the wheels feel, and the true wheel-to-pitch coupling, from the model.

    With the arm acceleration-controlled, rows theta_w and q0 of the reduced dynamics are
    ``M_ww a_w + M_w0 a_0 = tau_w + ...`` and ``M_0w a_w + M_00 a_0 = -tau_w + ...`` (the motor
    reacts on the body). Their sum gives ``a_0 = -beta a_w + ...`` with
    ``beta = (M_ww + M_w0) / (M_w0 + M_00)``, and then ``tau_w = (M_ww - M_w0 beta) a_w + ...``.

    Args:
        M: reduced inertia matrix (theta_w, q0, arm...).

    Returns:
        (J_n [kg m^2], beta [-]).
    """
    mww, mw0, m00 = M[0, 0], M[0, 1], M[1, 1]
    beta = (mww + mw0) / (mw0 + m00)
    return mww - mw0 * beta, beta
