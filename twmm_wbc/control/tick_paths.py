"""The two paths of a :class:`~twmm_wbc.control.controller.Controller`'s tick after its checks.

:class:`TickPaths` is a base class of the controller, not used alone. The general path runs
each part's own methods (any parts: a user's subclass, a plugin); the compiled path runs the
parts' kernels in one call on the packed buffer (:mod:`twmm_wbc.compiled.tick`, when the parts
are exactly one of its ``COMPILED_CONFIGURATIONS``); both give the same torques to the last
bit. The parts on the sagittal view (pitch model, balancer, a task on the sagittal view) get
the tick's terms' own view of it, ``Terms.sagittal``
(:class:`~twmm_wbc.robot.terms.SagittalTerms`), filled here.
"""

from __future__ import annotations

import numpy as np

from ..compiled.kernels import XZ, id_feedforward
from ..compiled.tick import (
    chain_tail,
    ee_step,
    ee_tail,
    hold_tail,
    spatial_tail,
    tail_head,
    tail_rest,
)
from ..robot.sagittal import sagittal_dynamics
from ..robot.terms import SagittalTerms
from .cog_kernels import check_solvable
from .cog_task import select_rows
from .command import Command, Torques

__all__ = ["TickPaths"]


class TickPaths:
    """The controller's tick after the measurement and command are checked: the general path
    and the compiled ones, and the torques they end in (a base of
    :class:`~twmm_wbc.control.controller.Controller`)."""

    def _sagittal(self, cog) -> SagittalTerms:
        """The sagittal view of this tick (the terms' own, ``Terms.sagittal``), filled: the
        x, z rows of the arm CoG ``cog`` (the sagittal projection) with the arm's mass (its qr,
        vr are loaded with the measurement, its M, h computed when a part reads them)."""
        sag = self._sag
        select_rows(XZ, cog.pos, cog.vel, cog.J, cog.dJdq, sag.cog.pos, sag.cog.vel,
                    sag.cog.J, sag.cog.dJdq)  # fmt: skip
        sag.cog.mass = self.robot.arm_mass
        return sag

    def _arm_accelerations(self, cmd: Command, c: np.ndarray, nu: np.ndarray,
                           with_ee: bool) -> np.ndarray:  # fmt: skip
        """The arm task's accelerations over (q0, arm) [rad/s^2] of this tick (the general
        path): the CoG task (with the lateral margin's lean, the end effector's correction in
        its null space and, for "cog-qp", the QP's limits) or a task on the sagittal view (the
        joint hold, a plugin's; with the tick's sagittal terms if it reads them)."""
        task, terms, r = self._task, self._terms, self.robot
        if task is None:
            sag = self._sagittal(terms.cog) if self._sag_task else self._sag
            return self.arm_task.accelerations(sag, sag.qr, sag.vr, cmd)
        task.set_command(cmd)
        if self._y_row and getattr(cmd, "y_cog", None) is None:
            lat = self.lateral
            task.set_lateral(lat.y_cog_cmd, lat.dy_cog_cmd, lat.ddy_cog_cmd)
        limit = with_ee and self._qp  # "cog-qp" with the end effector: the QP limits it
        qdd = (task.target if limit else task.step)(terms.cog, self._q, self._nu_task)
        if with_ee:  # below the CoG task, in its null space
            qdd = self.ee_task.step(terms, c, nu, self._nu_task, r.R * self._ddqw, self._dw,
                                    task.jacobian, task.w_inv, qdd)  # fmt: skip
        if limit:
            qdd = task.limit(self._q, self._nu_task, qdd)
        return qdd

    def _general_step(self, cmd: Command, c: np.ndarray, nu: np.ndarray, w_cmd: float,
                      with_ee: bool) -> Torques:  # fmt: skip
        """One tick through each part's own methods (any parts), at the yaw rate command
        w_cmd [rad/s]."""
        r, sag, terms = self.robot, self._sag, self._terms
        cl, nl = c.tolist(), nu.tolist()  # the scalars as Python floats (faster arithmetic)
        q0, dq0 = cl[3], nl[2]
        terms.update(c, nu, self._need_dynamics, with_ee)
        cog = terms.cog
        if self._sag_dynamics:  # for the exact pitch model and a task on the sagittal view
            sagittal_dynamics(terms.M, terms.h, r.R, sag.M, sag.h)
        # heading and lateral margin: the yaw rate the margin allows, the CoG lean it asks
        w_max = self.lateral.update(cog, q0, nl[0], self.yaw_loop.w_ref)
        ddq_arm = self._arm_accelerations(cmd, c, nu, with_ee)[1:]
        # balance layer on the sagittal projection (eq. 32-36)
        self._pitch_reference(cmd, cl, nl)
        dw = self.yaw_loop.yaw_acceleration(cl[2], nl[1], w_cmd, w_max)
        pm = self._pm
        self.pitch_model.compute(self._sagittal(cog), q0, ddq_arm, pm)
        ddqw = self.balancer.wheel_acceleration(q0, dq0, self._ref, pm)
        # the wheel DOB's two channels (eq. 5-6)
        dr = (nl[0] + 0.5 * r.W * nl[1]) / r.R
        dl = (nl[0] - 0.5 * r.W * nl[1]) / r.R
        tau_r, tau_l = self.wheel_dob.clipped_torques(r.R * ddqw, dw, dr, dl, self._wheel_limit)
        # arm joint DOB (eq. 45), alone or on the residual of the 3D inverse dynamics
        if self._use_id:
            ddq0 = pm[0] - pm[1] * ddqw - pm[2]  # the predicted pitch (eq. 32)
            id_feedforward(terms.M, terms.h, r.R * ddqw, dw, ddq0, ddq_arm, self.arm_nominal,
                           self._ddnu, self._tau_ff)  # fmt: skip
        tau_arm = np.empty(self.n_arm)
        self.joint_dob.torques(self._nu_arm, ddq_arm, self._tau_ff, tau_arm)
        return self._torques(ddqw, dw, tau_r, tau_l, tau_arm)

    def _compiled_step(self, cmd: Command, c: np.ndarray, nu: np.ndarray, w_cmd: float,
                       with_ee: bool) -> Torques:  # fmt: skip
        """One tick of the compiled parts (:mod:`twmm_wbc.compiled.tick`): Pinocchio's terms,
        the command's checks, then one :func:`~twmm_wbc.compiled.tick.spatial_tail` call
        (:func:`~twmm_wbc.compiled.tick.chain_tail` for a planar chain that reads no dynamics;
        with ``with_ee``, an active end-effector target, :func:`~twmm_wbc.compiled.tick.ee_tail`
        after the end effector's Pinocchio terms); "cog-qp": ``tail_head``, the end
        effector's task (``ee_step``), the QP's limits, then ``tail_rest`` on the
        accelerations."""
        r, terms, task, buf = self.robot, self._terms, self._task, self._buf
        # (the chain tail reads Pinocchio's subtree CoM Jacobian alone)
        chain_only = self._chain_tail and not with_ee and not self._qp and task is not None
        if chain_only:
            Js = terms.chain_jacobian()
        else:
            Mf, hf, oM, Js = terms.pinocchio_terms(c, nu, self._need_dynamics, False, with_ee)
        chain = terms.planar_chain and not with_ee
        if task is None:
            return self._compiled_hold_step(cmd, w_cmd, Mf, hf, oM, Js, chain)
        hold_cmd = task.unset(cmd)
        if not hold_cmd:
            task.read_command(cmd)
        lean_cmd = self._y_row and getattr(cmd, "y_cog", None) is None
        v_cmd = cmd.v
        velocity_mode = v_cmd is not None
        if velocity_mode:
            v_cmd = self._speed_command(v_cmd)
            loop = self.velocity_loop
            if hold_cmd:  # the held CoG, at rest
                q0_eq = self._equilibrium_pitch(task.hold.item(0))
                dq0_eq = ddq0_eq = 0.0
            else:
                q0_eq = self._equilibrium_pitch()
                dq0_eq, ddq0_eq = self._equilibrium_rates()
            self.q0_eq = loop.q0_eq = q0_eq
            loop.dq0_eq, loop.ddq0_eq = dq0_eq, ddq0_eq
        else:
            self._pitch_reference(cmd, c, nu)
            v_cmd = q0_eq = dq0_eq = ddq0_eq = 0.0
        tau_arm = np.empty(self.n_arm)
        f, lay, com = buf.f, buf.lay, terms.com_terms
        masses = (r.body_mass, r.arm_mass, r.total_mass)
        if self._qp:  # the CoG task, the end effector's in its null space, the QP
            w_max, V, det = tail_head(f, lay, Mf, hf, oM, *com, Js, *masses, chain, hold_cmd,
                                      lean_cmd)  # fmt: skip
            task.V = V
            if not det > 1e-18:
                check_solvable(det)
            qdd = task.solution
            if with_ee:
                ee = self.ee_task
                ee.ok = ee_step(f, lay, *terms.ee_pinocchio())
                qdd = ee.solution
            # the QP's solution nearest it within the limits
            qdd = task.limit(self._q, self._nu_task, qdd)
            ddqw, tau_r, tau_l, dw = tail_rest(f, lay, qdd, masses[1], velocity_mode, True,
                                               q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, w_max,
                                               tau_arm)  # fmt: skip
        elif with_ee:  # the CoG task and the end effector's in its null space, one call
            ee = self.ee_task
            ddqw, tau_r, tau_l, dw, V, det, ok = ee_tail(
                f, lay, Mf, hf, oM, *com, Js, *masses, hold_cmd, lean_cmd, *terms.ee_pinocchio(),
                velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, tau_arm)  # fmt: skip
            task.V = V
            if not det > 1e-18:
                check_solvable(det)
            ee.ok = ok
        else:
            if chain_only:  # a planar chain without the dynamics: com and Js alone
                ddqw, tau_r, tau_l, dw, V, det = chain_tail(
                    f, lay, com[0], Js, *masses, hold_cmd, lean_cmd, velocity_mode, q0_eq,
                    dq0_eq, ddq0_eq, v_cmd, w_cmd, tau_arm)  # fmt: skip
            else:
                ddqw, tau_r, tau_l, dw, V, det = spatial_tail(
                    f, lay, Mf, hf, oM, *com, Js, *masses, chain, hold_cmd, lean_cmd,
                    velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd, tau_arm)  # fmt: skip
            task.V = V
            if not det > 1e-18:
                check_solvable(det)
        self._sag.cog.mass = terms.cog.mass = masses[1]
        return self._torques(ddqw, dw, tau_r, tau_l, tau_arm)

    def _compiled_hold_step(self, cmd: Command, w_cmd: float, Mf: np.ndarray, hf: np.ndarray,
                            oM: np.ndarray, Js: np.ndarray, chain: bool) -> Torques:  # fmt: skip
        """The compiled tick of the joint hold (:func:`~twmm_wbc.compiled.tick.hold_tail`)
        after Pinocchio's terms ``Mf``, ``hf``, ``oM``, ``Js`` (``chain``: the planar
        chain's): the pitch reference of pitch
        mode here, velocity mode's in the kernel about the loop's equilibrium (which the hold
        does not move)."""
        r, buf, loop = self.robot, self._buf, self.velocity_loop
        q_cmd = self._hold.command(cmd)
        v_cmd = cmd.v
        velocity_mode = v_cmd is not None
        if velocity_mode:
            v_cmd = self._speed_command(v_cmd)
            q0_eq, dq0_eq, ddq0_eq = float(loop.q0_eq), float(loop.dq0_eq), float(loop.ddq0_eq)
        else:
            self._pitch_reference(cmd, self._c, self._nu)
            v_cmd = q0_eq = dq0_eq = ddq0_eq = 0.0
        tau_arm = np.empty(self.n_arm)
        arm_mass = r.arm_mass
        ddqw, tau_r, tau_l, dw = hold_tail(
            buf.f, buf.lay, Mf, hf, oM, *self._terms.com_terms, Js, r.body_mass, arm_mass,
            r.total_mass, chain, q_cmd, velocity_mode, q0_eq, dq0_eq, ddq0_eq, v_cmd, w_cmd,
            tau_arm)  # fmt: skip
        self._sag.cog.mass = self._terms.cog.mass = arm_mass
        return self._torques(ddqw, dw, tau_r, tau_l, tau_arm)

    def _torques(self, ddqw: float, dw: float, tau_r: float, tau_l: float,
                 tau_arm: np.ndarray) -> Torques:  # fmt: skip
        """Keep what :meth:`log` and the next tick read; the tick's torques (the wheels'
        capped by :attr:`traction`, the cap fed back to the wheel DOB)."""
        self._ddqw, self._dw = ddqw, dw
        self._cog_pos = pos = self._terms.cog.pos
        if self.traction is not None:
            c, nu = self._c, self._nu
            tau_r, tau_l = self.traction.limit(tau_r, tau_l, c.item(3), pos.item(1), pos.item(2),
                                               nu.item(0), nu.item(1))  # fmt: skip
            if self.traction.limited:
                self.wheel_dob.applied(tau_r, tau_l)
        self._log = None
        out = self.guard.applied(Torques(tau_r + tau_l, tau_r, tau_l, tau_arm))
        est_in = self._est_in
        est_in.tau_arm, est_in.tau_w, est_in.ddqw = out.tau_arm, out.tau_w, ddqw
        return out
