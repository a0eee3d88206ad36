"""Putting a :class:`~twmm_wbc.control.controller.Controller` at a state, and at a changed model.

:class:`ControllerReset` is a base class of the controller, not used alone: :meth:`reset`
puts every part at the measured state (the observers, the integrators, the CoG and posture
the arm holds, the DOBs' nominal inertias at this posture, the compiled tick's constants);
:meth:`_model_changed` refreshes what ``reset`` read from the model after the estimator wrote a
new estimate into it.
"""

from __future__ import annotations

import numpy as np

from ..robot.sagittal import sagittal_dynamics
from ..robot.state import State
from .observers import wheel_nominal_inertia
from .posture import check_posture
from .velocity import EQ_PLAN, LEAN, LEAN_FF

__all__ = ["ControllerReset"]


class ControllerReset:
    """The controller's reset and its refresh on a new estimate (a base of
    :class:`~twmm_wbc.control.controller.Controller`; it works on the parts and buffers the
    controller's ``__init__`` set up)."""

    def reset(self, meas: State) -> None:
        """Put every part at the measured state: observers, integrators, the CoG and posture
        the arm holds, the DOBs' nominal inertias at this posture."""
        r = self.robot
        c, nu = self._load(meas)
        if self._task is not None:  # a singular start posture is refused, not a LinAlgError
            check_posture(r, c[6:], key="measurement.q", rows=self._task.rows, limits=False)
        self.guard.reset(meas)
        self._stopping = self._handover = False
        if self.estimator is not None:  # from the prior: the model without a payload
            self.estimator.reset(None, meas)
            self._est_in.tau_arm = np.zeros(self.n_arm)
            self._est_in.tau_w = self._est_in.ddqw = 0.0
        # the model at the state, with the prior's masses, before the terms below are taken
        # from Pinocchio's data (a robot driven through its sagittal view: the planar loop's 1)
        lean_gain = 1.0
        if not self.sagittal:
            lean_gain = r.gravity / r.sagittal.lean_acceleration(
                r.sagittal.reduced(meas)[0], cog_held=self._task is not None
            )
        M, h = r.dynamics(c, nu)
        Ms, hs = self._sag.M, self._sag.h
        sagittal_dynamics(M, h, r.R, Ms, hs)
        j_eff, beta = self._wheel_nominal(Ms)
        #: beta of eq. 32 at the reset posture (the exact one, from the model)
        self.beta_true = beta
        #: the lever [m] that makes s + L q0 the balance's slow coordinate (see _pitch_reference)
        self.lever = 0.0 if self.sagittal else r.R / beta
        rot = M[1, 1] * (2.0 * r.R / r.W) ** 2
        self.wheel_dob.dob.set_nominal([j_eff, rot])
        self.wheel_nominal = (j_eff, rot)
        self.arm_nominal[:] = np.diag(M)[3:]
        self.joint_dob.set_nominal(self.arm_nominal)
        dr, dl = meas.wheel_rates(r.R, r.W)
        self.wheel_dob.dob.reset([0.5 * (dr + dl), 0.5 * (dr - dl)])
        self.joint_dob.reset(nu[3:])
        self.balancer.reset(self._sag, meas)
        cog = r.arm_cog(c, nu)
        self._bumpless_start(cog, c, nu, M, h)
        self._posture[:] = c[6:]
        if self._task is not None:
            self._task.reset(cog, c[6:])
        else:
            self.arm_task.reset(self._sag, meas)
        self.q0_eq = self._equilibrium_pitch()
        self._eq_follow[:] = 0.0
        self._eq_follow[LEAN] = self.q0_eq
        # with the arm's CoG held only the body leans: the rigid lever point then runs ahead
        # by L lean, which is planned motion (docs/robot-3d.md, "Speed or position")
        self.velocity_loop.lean_planned = self._task is not None and not self.sagittal
        self.velocity_loop.state[LEAN_FF] = 0.0  # the loop restarts: no lean planned
        self.velocity_loop.state[EQ_PLAN] = self.q0_eq
        self._s0 = self.lever * (c[3] - (self.q0_eq if self.velocity_loop.lean_planned else 0.0))
        s_c, v_c = self._slow(c, nu)
        self.velocity_loop.reset(s_c, v_c, c[3], self.q0_eq)
        self.velocity_loop.lean_gain = lean_gain
        self.yaw_loop.reset(c[2], nu[1])
        can_lean = self._task is not None and 1 in self._task.rows
        self.lateral.reset(cog, can_lean, c[3], nu[0], nu[1])
        if can_lean:  # the CoG task holds the y the lean starts from
            self._task.hold[1] = self.lateral.y_hold
        task = self._task
        self._buf.set_constants(
            r=r.R, w=r.W, gravity=r.gravity, dt=self.dt, lever=self.lever, s0=self._s0,
            wheel_limit=self._wheel_limit, use_id=float(self._use_id),
            k_posture=task.gains.k_posture if task is not None else 0.0,
            use_posture=float(task is not None and task.uses_posture),
            balance_dt=getattr(self.balancer, "dt", self.dt), dynamics=float(self._need_dynamics),
            iv_pitch=self._terms.iv_pitch,
        )  # fmt: skip
        if self.traction is not None:
            self.traction.reset()
        self.fallen = False
        self._ready = True
        self._log = {}

    def _wheel_nominal(self, Ms: np.ndarray) -> tuple[float, float]:
        """The wheel DOB's nominal translational inertia [kg m^2] and beta from the sagittal
        inertia matrix ``Ms``: the effective one, or with ``wheel_nominal="paper"`` the
        paper's (m_w + m_0 + m_d) R^2."""
        j_eff, beta = wheel_nominal_inertia(Ms)
        if self.config.wheel_nominal == "paper":
            r = self.robot
            j_eff = (r.wheel_mass + r.body_mass + r.arm_mass) * r.R**2
        return j_eff, beta

    def _bumpless_start(self, cog, c: np.ndarray, nu: np.ndarray, M: np.ndarray,
                        h: np.ndarray) -> None:  # fmt: skip
        """The pitch model at the measured state, at rest, and the balancer's start there
        (:meth:`~twmm_wbc.control.interfaces.Balancer.bumpless_start`: the backstepping law's
        integral starts where it asks no wheel acceleration). Not on a robot driven through
        its sagittal view: the paper's controller starts the integral at zero (exp1-3 are
        pinned so; with the VDIP at q0 = 0 both starts are zero, with the exact coupling
        not)."""
        pm = self._pm
        self.pitch_model.compute(self._sagittal(cog), c[3], np.zeros(self.n_arm), pm)
        if not self.sagittal:
            self.balancer.bumpless_start(pm)

    def _model_changed(self, c: np.ndarray) -> None:
        """The estimator wrote a new estimate into the model (the tick's terms and masses
        read it from there): refresh
        what :meth:`reset` read from the model, the DOBs' nominal inertias at the chart ``c``
        (the rotational channel's kept, as the planar controller's), the body's CoM and the
        equilibrium lean (the CoG task's follows the masses by itself; the others' is the
        static equilibrium at the measured posture, as the planar controller's)."""
        r = self.robot
        lever = r.model.inertias[r.pitch_id].lever
        self._body_com = (float(lever[0]), float(lever[2]))
        self._eq_key = None
        if self._task is None:
            self.q0_eq = self.velocity_loop.q0_eq = r.static_equilibrium_pitch(c[6:])
        M, _ = r.dynamics(c, np.zeros(r.n))
        Ms, hs = np.zeros_like(self._sag.M), np.zeros_like(self._sag.h)
        sagittal_dynamics(M, np.zeros(r.n), r.R, Ms, hs)
        j_eff, _ = self._wheel_nominal(Ms)
        self.wheel_nominal = (j_eff, self.wheel_nominal[1])
        self.wheel_dob.dob.set_nominal(list(self.wheel_nominal))
        self.arm_nominal[:] = np.diag(M)[3:]
        self.joint_dob.set_nominal(self.arm_nominal)
