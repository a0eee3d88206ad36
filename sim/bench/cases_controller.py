"""Benchmark cases of the controller: its parts, its step, the peer (Pink) and its floor.

The controller steps replay a recorded closed-loop run (:func:`replay_case`), so they time the
controller on its normal path, observers and QP included, without the plant. Each public
function here is, or returns, a :attr:`~.framework.Benchmark.make` factory:
``(ctx, quick) -> Case``. The entries that name them are in :data:`.cases.BENCHMARKS`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from twmm_wbc.robot.state import State

from ..plant.sagittal import Plant
from .framework import RESET_PITCH, BenchContext, Case

#: Controller options of the scaling pair. With a diagonal joint DOB (the paper's, cut-off
#: 80 rad/s) an arm of five or more links of this mass split does not balance: the light distal
#: links feel an effective inertia 1/(M^-1)_ii tens of times below M_ii, and the discrete DOB
#: loop goes unstable. Inverse dynamics with a slow DOB on the residual balances both arms.
SCALING_OPTIONS = {"arm_torque": "id", "cutoff_joint": 1.0}

Factory = Callable[[BenchContext, bool], Case]


def balance_step(ctx: BenchContext, quick: bool) -> Case:
    """The balance layer alone, as the tick runs it: the VDIP pitch model (eq. 33-35) from the
    tick's terms, then one BacksteppingBalancer call (eq. 14-36, 44)."""
    import numpy as np

    from twmm_wbc.control.balance import BacksteppingBalancer
    from twmm_wbc.control.pitch_model import VDIPPitchModel

    robot = ctx.plant.robot
    qr, vr = robot.reduced(ctx.state0)
    terms = robot.terms(qr, vr)
    source, bal = VDIPPitchModel(robot), BacksteppingBalancer()
    n = 200 if quick else 2000
    q0, dq0 = ctx.state0.q0, ctx.state0.dq0
    ref, pm, ddq_arm = np.zeros(3), np.zeros(3), np.zeros(robot.n_arm)

    def run() -> None:
        for _ in range(n):
            source.compute(terms, q0, ddq_arm, pm)
            bal.wheel_acceleration(q0, dq0, ref, pm)

    return Case(run=run, calls=n, prepare=bal.reset)


def robot_terms(ctx: BenchContext, quick: bool) -> Case:
    """PlanarRobot.terms: the reduced dynamics and the arm CoG terms of one state."""
    robot = ctx.plant.robot
    qr, vr = robot.reduced(ctx.state0)
    n = 100 if quick else 1000

    def run() -> None:
        for _ in range(n):
            robot.terms(qr, vr)

    return Case(run=run, calls=n)


def _cog_command(x0: float, z0: float):
    """A CoG command that keeps the task busy: x sways +-20 mm at 0.5 Hz, z holds.

    Args:
        x0: the CoG x it sways about [m].
        z0: the CoG z it holds [m].

    Returns:
        The command as a function of time [s].
    """
    from twmm_wbc.control.controller import Command

    w = math.pi

    def command(t: float) -> Command:
        s, c = math.sin(w * t), math.cos(w * t)
        return Command(x_cog=x0 + 0.02 * s, dx_cog=0.02 * w * c, ddx_cog=-0.02 * w * w * s,
                       z_cog=z0)  # fmt: skip

    return command


def _record(robot, state0: State, ticks: int, cog_mode: bool, **options):
    """Measurements and commands of a closed-loop run (controller + plant), to replay.

    Replaying them into a fresh controller with the same options reproduces the run's
    internal states exactly (everything is deterministic), so a timed replay measures the
    controller on its normal path, observers and QP included, without the plant.

    Args:
        robot: the robot of the plant and the controller (driven through its sagittal view).
        state0: the initial state.
        ticks: control ticks to record.
        cog_mode: arm mode "cog" with a swaying CoG command, else "hold" with a zero command.
        **options: further Controller options (default: no estimator, the paper's
            tick; the payload estimator's case sets one).

    Returns:
        The controller after the run and the list of (measurement, command) of every tick.
    """
    from twmm_wbc.control.controller import Command, Controller

    plant = Plant(robot)
    options = {"arm_task": "cog" if cog_mode else "hold", "estimator": None, **options}
    ctrl = Controller(robot, sagittal=True, **options)
    plant.reset(state0)
    ctrl.reset(state0)
    if cog_mode:
        planar = plant.robot
        x0, z0 = planar.arm_cog(*planar.reduced(state0)).pos
        command = _cog_command(float(x0), float(z0))
    else:
        cmd0 = Command()

        def command(t: float) -> Command:
            return cmd0

    ticks_out = []
    for k in range(ticks):
        meas = plant.state
        cmd = command(k * plant.dt)
        ticks_out.append((meas, cmd))
        tau = ctrl.step(meas, cmd)
        plant.step(tau)
    return ctrl, ticks_out


def replay_case(robot, state0: State, quick: bool, cog_mode: bool, **options) -> Case:
    """Controller.step replaying a recorded closed-loop run (see :func:`_record`).

    Args:
        robot: the robot of the recorded run and the controller.
        state0: the initial state of the recorded run.
        quick: 50 ticks instead of 500.
        cog_mode: arm mode "cog" (swaying CoG command) instead of "hold".
        **options: further Controller options.

    Returns:
        The case; its extra reports the ticks, whether the robot fell and, for a QP CoG task,
        how many ticks ended in each solver status.

    Raises:
        RuntimeError: the recorded run fell (a setup error of the benchmark).
    """
    ctrl, ticks = _record(robot, state0, 50 if quick else 500, cog_mode, **options)
    if ctrl.fallen:  # the zero-torque path of a fallen robot is not worth timing
        raise RuntimeError(f"bench: the recorded run fell (options {options}); fix the setup")
    step = ctrl.step
    first = ticks[0][0]

    def prepare() -> None:
        ctrl.reset(first)

    def run() -> None:
        for meas, cmd in ticks:
            step(meas, cmd)

    def extra() -> dict:
        out = {"ticks": len(ticks), "fallen": bool(ctrl.fallen)}
        task = ctrl.arm_task
        if hasattr(task, "status"):
            ctrl.reset(first)
            counts: dict[str, int] = {}
            for meas, cmd in ticks:
                step(meas, cmd)
                counts[task.status] = counts.get(task.status, 0) + 1
            out["qp_status"] = counts
        return out

    return Case(run=run, calls=len(ticks), prepare=prepare, extra=extra)


def controller_step(ctx: BenchContext, quick: bool) -> Case:
    """Controller.step with the arm held (the default options)."""
    return replay_case(ctx.robot, ctx.state0, quick, cog_mode=False)


def controller_step_payload(ctx: BenchContext, quick: bool) -> Case:
    """Controller.step in arm mode "cog" (WPI) with the payload estimator on
    (``estimator="payload-rls"``): the estimator's cost is the difference to
    controller_step_cog_wpi."""
    return replay_case(ctx.robot, ctx.state0, quick, cog_mode=True, estimator="payload-rls")


def controller_step_inertial(ctx: BenchContext, quick: bool) -> Case:
    """As :func:`controller_step_payload` with the inertial estimator (``"inertial-rls"``:
    link masses, payload, body moment)."""
    return replay_case(ctx.robot, ctx.state0, quick, cog_mode=True,
                       estimator="inertial-rls")  # fmt: skip


def cog_step(solver: str) -> Factory:
    """Controller.step in arm mode "cog" with the given CoG solver.

    Args:
        solver: "wpi" (arm task "cog"), "qp-fast:<backend>" or "qp:<backend>" (arm task
            "cog-qp" with the backend, kept across ticks or called through qpsolvers).
    """

    def make(ctx: BenchContext, quick: bool) -> Case:
        from twmm_wbc.control.cog_qp import cog_solver_variants

        options = cog_solver_variants()[solver]
        return replay_case(ctx.robot, ctx.state0, quick, cog_mode=True, **options)

    return make


def cog_solvers() -> list[str]:
    """The CoG solvers to time: WPI, then the fast QP path and the generic QP of every
    installed backend (:func:`twmm_wbc.control.cog_qp.cog_solver_variants`)."""
    from twmm_wbc.control.cog_qp import cog_solver_variants

    return list(cog_solver_variants())


def _knv_gains(n: int):
    """CoG-task gains for an n-link arm: knv = 80 on joint 1 and 20 on the others."""
    from twmm_wbc.control.cog_kernels import CoGGains

    return CoGGains(knv=(80.0, *((20.0,) * (n - 1))))


def cog_step_arm(n: int) -> Factory:
    """The CoG-mode controller step (WPI) with an n-link arm on the same base (scaling).

    Args:
        n: arm links; the arm keeps the mass and reach of the 3-link arm.
    """

    def make(ctx: BenchContext, quick: bool) -> Case:
        from twmm_wbc.robot.loading import robot_from_params
        from twmm_wbc.robot.params import RobotParams

        robot = robot_from_params(RobotParams.with_arm(n))
        q = np.radians([-20, 30, 30, 25, 20, 15, 10, 5, 5, 5][:n]) if n != 3 else ctx.state0.q
        st = State.planar(q0=RESET_PITCH, q=q, dq=np.zeros(n))
        return replay_case(robot, st, quick, cog_mode=True, cog=_knv_gains(n),
                           **SCALING_OPTIONS)  # fmt: skip

    return make


def pink_solve_ik(ctx: BenchContext, quick: bool) -> Case | None:
    """The peer: Pink's solve_ik with a ComTask and a PostureTask on the same robot (DAQP).

    Returns:
        The case, or None if Pink is not installed (the 'bench' extra).
    """
    try:
        import pink
        from pink.tasks import ComTask, PostureTask
    except ImportError:
        return None
    import qpsolvers

    solver = "daqp" if "daqp" in qpsolvers.available_solvers else "osqp"
    robot = ctx.plant.robot
    q = ctx.q.copy()
    conf = pink.Configuration(robot.model, robot.model.createData(), q)
    com = ComTask(cost=1.0)
    com.set_target(
        pin.centerOfMass(robot.model, robot.model.createData(), q) + np.array([0.01, 0, 0])
    )
    posture = PostureTask(cost=1e-3)
    posture.set_target(q)
    tasks = [com, posture]
    n = 50 if quick else 500

    def run() -> None:
        for _ in range(n):
            pink.solve_ik(conf, tasks, 1e-3, solver=solver)

    return Case(run=run, calls=n, extra=lambda: {"solver": solver})


def pin_all_terms(ctx: BenchContext, quick: bool) -> Case:
    """pin.computeAllTerms on the controller's model: the floor of the controller."""
    m, d = ctx.plant.robot.model, ctx.plant.robot.data
    q, v = ctx.q, ctx.v
    n = 200 if quick else 2000

    def run() -> None:
        for _ in range(n):
            pin.computeAllTerms(m, d, q, v)

    return Case(run=run, calls=n)
