"""Benchmark cases of the controller for every robot: its parts, its step, the peer (Pink)
and its floor.

The controller steps replay a recorded closed-loop run (:func:`~.framework.record_closed_loop`,
then :func:`~.framework.replaying`), so they time the controller on its normal path, observers
and QP included, without the plant: the paper's sagittal tick (:func:`replay_case`) and the 3D
tick of a robot driving at 0.5 m/s and turning at 0.33 rad/s with the CoG held
(:func:`controller3d_step`).
Each public function here is, or returns, a :attr:`~.framework.Benchmark.make` factory:
``(ctx, quick) -> Case``. The entries that name them are in :data:`.cases.BENCHMARKS`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from twmm_wbc.robot.state import State

from ..plant.exact import Plant3D
from ..plant.sagittal import Plant
from .framework import RESET_PITCH, BenchContext, Case, record_closed_loop, replaying

#: the command of the recorded 3D runs: the figure-eight's speed [m/s] and yaw rate [rad/s]
V, W = 0.5, 0.5 / 1.5

#: Controller options of the scaling pair. With a diagonal joint DOB (the paper's, cut-off
#: 80 rad/s) an arm of five or more links of this mass split does not balance: the light distal
#: links feel an effective inertia 1/(M^-1)_ii tens of times below M_ii, and the discrete DOB
#: loop goes unstable. Inverse dynamics with a slow DOB on the residual balances both arms.
SCALING_OPTIONS = {"arm_torque": "id", "cutoff_joint": 1.0}

Factory = Callable[[BenchContext, bool], Case]


def balance_step(ctx: BenchContext, quick: bool) -> Case:
    """The balance layer alone, as the tick runs it: the VDIP pitch model (eq. 33-35) from the
    tick's terms, then one BacksteppingBalancer call (eq. 14-36, 44)."""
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


def replay_case(robot, state0: State, quick: bool, cog_mode: bool, **options) -> Case:
    """Controller.step of the paper's tick (the robot driven through its sagittal view)
    replaying a closed-loop run of the controller and the sagittal plant
    (:func:`~.framework.record_closed_loop`) into the controller that ran it.

    Args:
        robot: the robot of the plant and the controller.
        state0: the initial state of the recorded run.
        quick: 50 ticks instead of 500.
        cog_mode: arm mode "cog" with a swaying CoG command, else "hold" with a zero command.
        **options: further Controller options (default: no estimator, the paper's tick).

    Returns:
        The case; its extra reports the ticks, whether the robot fell and, for a QP CoG task,
        how many ticks ended in each solver status.

    Raises:
        RuntimeError: the recorded run fell (a setup error of the benchmark).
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

    ticks = record_closed_loop(plant, ctrl, command, 50 if quick else 500)
    if ctrl.fallen:  # the zero-torque path of a fallen robot is not worth timing
        raise RuntimeError(f"bench: the recorded run fell (options {options}); fix the setup")
    step = ctrl.step
    first = ticks[0][0]

    def prepare() -> None:
        ctrl.reset(first)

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

    return replaying(ctrl, ticks, prepare, extra)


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


def _pink_case(model, q: np.ndarray, quick: bool, ee: bool = False) -> Case | None:
    """The peer: Pink's solve_ik with a ComTask (the CoG 1 cm ahead), a FrameTask on the end
    effector "ee" (position, if ``ee``) and a PostureTask, with DAQP (else OSQP).

    Args:
        model: the robot's Pinocchio model.
        q: its configuration (Pinocchio's).
        quick: 50 calls instead of 500.
        ee: with the end-effector task.

    Returns:
        The case, or None if Pink is not installed (the 'bench' extra).
    """
    try:
        import pink
        from pink.tasks import ComTask, FrameTask, PostureTask
    except ImportError:
        return None
    import qpsolvers

    solver = "daqp" if "daqp" in qpsolvers.available_solvers else "osqp"
    conf = pink.Configuration(model, model.createData(), q)
    com = ComTask(cost=1.0)
    com.set_target(pin.centerOfMass(model, model.createData(), q) + np.array([0.01, 0, 0]))
    tasks = [com]
    if ee:
        frame = FrameTask("ee", position_cost=1.0, orientation_cost=0.0)
        frame.set_target(conf.get_transform_frame_to_world("ee"))
        tasks.append(frame)
    posture = PostureTask(cost=1e-3)
    posture.set_target(q)
    tasks.append(posture)
    n = 50 if quick else 500

    def run() -> None:
        for _ in range(n):
            pink.solve_ik(conf, tasks, 1e-3, solver=solver)

    return Case(run=run, calls=n, extra=lambda: {"solver": solver})


def pink_solve_ik(ctx: BenchContext, quick: bool) -> Case | None:
    """The peer of the paper's tick: Pink with a ComTask and a PostureTask on the same robot
    (:func:`_pink_case`)."""
    return _pink_case(ctx.plant.robot.model, ctx.q.copy(), quick)


def pin_all_terms(ctx: BenchContext, quick: bool) -> Case:
    """pin.computeAllTerms on the controller's model: the floor of the controller."""
    m, d = ctx.plant.robot.model, ctx.plant.robot.data
    q, v = ctx.q, ctx.v
    n = 200 if quick else 2000

    def run() -> None:
        for _ in range(n):
            pin.computeAllTerms(m, d, q, v)

    return Case(run=run, calls=n)


@functools.cache
def _setup(robot: str):
    """The robot of the 3D cases, its posture (at rest, the Panda's elbow at -1.5 rad) and
    the initial state (driving at V, W, static pitch)."""
    from twmm_wbc.robot.loading import load_robot

    from ..run.engine_compare import rest_posture

    r = load_robot(robot)
    q = rest_posture(r)
    if robot == "panda":
        q[3] = -1.5
    state0 = State(q0=r.static_equilibrium_pitch(q), q=q, dq=np.zeros(r.n_arm), v=V, dpsi=W)
    return r, q, state0


def _controller(robot: str, ee: bool, options: tuple = ()):
    """A fresh controller of ``robot`` and the end-effector target it holds with ``ee`` (the
    start position 3 cm further forward, in the vehicle frame); ``options``: (name, value)
    pairs of the controller's options (e.g. its estimator; none: its defaults)."""
    from twmm_wbc.control.controller import Controller

    r, _, state0 = _setup(robot)
    ctrl = Controller(r, **dict(options))
    target = None
    if ee:
        target = r.ee(state0.chart(), state0.rates()).pose.translation + np.array([0.03, 0, 0])
    return ctrl, target


def _reset(ctrl, target, state0) -> None:
    """Reset ``ctrl`` to ``state0`` and hand its end-effector task ``target`` (if any)."""
    ctrl.reset(state0)
    if target is not None:
        ctrl.ee_task.set_target(target, frame="vehicle")


@functools.cache
def _recorded(robot: str, ticks: int, ee: bool):
    """The ticks of a 3D closed-loop run (Plant3D, the default controller, the command V, W)
    of ``ticks`` ticks, and whether it stayed up."""
    from twmm_wbc.control.controller import Command

    r, _, state0 = _setup(robot)
    plant = Plant3D(r)
    ctrl, target = _controller(robot, ee)
    plant.reset(state0)
    _reset(ctrl, target, state0)
    cmd = Command(v=V, w=W)
    return record_closed_loop(plant, ctrl, lambda t: cmd, ticks), not ctrl.fallen


def controller3d_step(robot: str, ee: bool = False, options: tuple = ()):
    """A factory timing Controller.step on a recorded 3D run of ``robot``, with
    an end-effector target below the CoG task if ``ee``, with the controller ``options``
    (:func:`_controller`; the recorded run's controller has the defaults)."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        n = 50 if quick else 500
        r, _, state0 = _setup(robot)
        ticks, upright = _recorded(robot, n, ee)
        ctrl, target = _controller(robot, ee, options)

        def prepare() -> None:
            _reset(ctrl, target, state0)

        def extra() -> dict:
            rows = len(ctrl.parts()["task"].rows)
            est = ctrl.estimator
            return {"fallen": not upright, "ticks": n, "n_arm": r.n_arm, "cog_rows": rows,
                    "ee_task": ee, "arm_torque": ctrl.config.arm_torque,
                    "estimator": None if est is None else type(est).__name__,
                    "estimator_updates": None if est is None else est.updates}  # fmt: skip

        return replaying(ctrl, ticks, prepare, extra)

    return make


def pink_solve_ik_3d(robot: str):
    """A factory of the peer on the 3D model of ``robot``: Pink with a ComTask, a FrameTask on
    the end effector (position) and a PostureTask (:func:`_pink_case`)."""

    def make(ctx: BenchContext, quick: bool) -> Case | None:
        r, _, state0 = _setup(robot)
        return _pink_case(r.model, r.q_pin(state0.chart()), quick, ee=True)

    return make
