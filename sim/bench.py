"""Micro-benchmarks behind ``twmm bench`` and ``bench/bench_plant.py``.

Each entry of :data:`BENCHMARKS` is a :class:`Benchmark`: a name, a description and a factory
that, given the shared :class:`BenchContext`, returns a :class:`Case` — an untimed ``prepare``
run before every round and a timed ``run`` that makes ``calls`` calls. Every benchmark is timed
over several rounds with :func:`time.perf_counter`, the rounds of all benchmarks interleaved
(:func:`time_interleaved`); the report gives the median and the minimum time per call over the
rounds. Add an entry (controller step, CoG task, ...) by appending to
:data:`BENCHMARKS`.

The numbers are for people: nothing here asserts a time.
"""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from twmm_wbc.errors import TwmmInputError
from twmm_wbc.params import TABLE4_POSTURE_DEG
from twmm_wbc.state import PhysicalState

from .plant import Plant

#: Pitch the plant is reset to before each timed round [rad]: near upright, so the robot does
#: not fall within a round and the plant keeps its minimum number of sub-steps.
RESET_PITCH = 0.01


def _noop() -> None:
    return None


@dataclass
class BenchContext:
    """Objects shared by the benchmarks (built once per run).

    Attributes:
        plant: the default plant (dt = 1 ms).
        state0: the physical state every plant round starts from.
        q, v, tau: a Pinocchio configuration, velocity and torque of that state.
    """

    plant: Plant
    state0: PhysicalState
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray

    @staticmethod
    def default(dt: float = 1e-3) -> BenchContext:
        plant = Plant(dt=dt)
        n = plant.robot.n_arm
        q_arm = np.radians(TABLE4_POSTURE_DEG) if n == 3 else np.zeros(n)
        state0 = PhysicalState(q0=RESET_PITCH, q=q_arm, dq=np.zeros(n))
        plant.reset(state0)
        q = plant.robot.chart_to_q(plant.y).copy()
        v = plant.v.copy()
        tau = np.zeros(plant.model.nv)
        return BenchContext(plant=plant, state0=state0, q=q, v=v, tau=tau)


@dataclass
class Case:
    """One prepared benchmark.

    Attributes:
        run: the timed work of one round; makes ``calls`` calls of the thing measured.
        calls: calls per round.
        prepare: untimed set-up before every round (e.g. a plant reset).
        extra: called once after all rounds; its dict goes into the report (e.g. sub-steps).
    """

    run: Callable[[], None]
    calls: int
    prepare: Callable[[], None] = _noop
    extra: Callable[[], dict] | None = None


@dataclass(frozen=True)
class Benchmark:
    """A named benchmark.

    Attributes:
        name: key in the report and the JSON file.
        description: what one call is.
        make: builds the :class:`Case` from the shared context; ``quick`` asks for few calls.
    """

    name: str
    description: str
    make: Callable[[BenchContext, bool], Case]


# ---------------------------------------------------------------------------------- entries
def _plant_step(ctx: BenchContext, quick: bool, method: str = "rolling") -> Case:
    plant = ctx.plant if method == "rolling" else Plant(ctx.plant.robot, dt=ctx.plant.dt,
                                                        method=method)  # fmt: skip
    steps = 50 if quick else 200
    tau_arm = np.zeros(plant.robot.n_arm)
    step = plant.step

    def prepare() -> None:
        plant.reset(ctx.state0)

    def run() -> None:
        for _ in range(steps):
            step(0.0, tau_arm)

    def extra() -> dict:
        # One untimed round to report the sub-steps the timed rounds used.
        plant.reset(ctx.state0)
        most = 0
        for _ in range(steps):
            step(0.0, tau_arm)
            most = max(most, plant.last_substeps)
        return {
            "max_substeps": most,
            "q0_end_deg": math.degrees(plant.state.q0),
            "dt": plant.dt,
        }

    return Case(run=run, calls=steps, prepare=prepare, extra=extra)


def _pin_aba(ctx: BenchContext, quick: bool) -> Case:
    """pin.aba on the rolling model, as each RK4 stage of Plant.step calls it."""
    plant = ctx.plant
    plant.reset(ctx.state0)
    m, d = plant._model, plant._data
    y, v = plant._y.copy(), plant._v.copy()
    tau = np.zeros(m.nv)
    n = 200 if quick else 2000

    def run() -> None:
        for _ in range(n):
            pin.aba(m, d, y, v, tau)

    return Case(run=run, calls=n)


def _pin_aba_full(ctx: BenchContext, quick: bool) -> Case:
    m, d = ctx.plant.model, ctx.plant.data
    q, v, tau = ctx.q, ctx.v, ctx.tau
    n = 200 if quick else 2000
    world = pin.Convention.WORLD

    def run() -> None:
        for _ in range(n):
            pin.aba(m, d, q, v, tau, world)

    return Case(run=run, calls=n)


def _pin_minverse(ctx: BenchContext, quick: bool) -> Case:
    m, d, q = ctx.plant.model, ctx.plant.data, ctx.q
    n = 200 if quick else 2000

    def run() -> None:
        for _ in range(n):
            pin.computeMinverse(m, d, q)

    return Case(run=run, calls=n)


def _balance_step(ctx: BenchContext, quick: bool) -> Case:
    from twmm_wbc.balance import BacksteppingBalancer, PitchModel

    robot = ctx.plant.robot
    qr, vr = robot.reduced(ctx.state0)
    vd = robot.vdip(qr, vr)
    bal = BacksteppingBalancer()
    n = 200 if quick else 2000
    st = ctx.state0

    def run() -> None:
        for _ in range(n):
            pm = PitchModel(vd.gamma(), vd.beta(), vd.eta(0.0))
            bal.wheel_acceleration(st.q0, st.dq0, 0.0, 0.0, 0.0, pm)

    return Case(run=run, calls=n, prepare=bal.reset)


def _robot_terms(ctx: BenchContext, quick: bool) -> Case:
    robot = ctx.plant.robot
    qr, vr = robot.reduced(ctx.state0)
    n = 100 if quick else 1000

    def run() -> None:
        for _ in range(n):
            robot.terms(qr, vr)

    return Case(run=run, calls=n)


def _cog_command(x0: float, z0: float):
    """A CoG command that keeps the task busy: x sways +-20 mm at 0.5 Hz, z holds."""
    from twmm_wbc.controller import Command

    w = math.pi

    def command(t: float) -> Command:
        s, c = math.sin(w * t), math.cos(w * t)
        return Command(x_cog=x0 + 0.02 * s, dx_cog=0.02 * w * c, ddx_cog=-0.02 * w * w * s,
                       z_cog=z0)  # fmt: skip

    return command


def _record(robot, state0: PhysicalState, ticks: int, cog_mode: bool, **options):
    """Measurements and commands of a closed-loop run (controller + plant), to replay.

    Replaying them into a fresh controller with the same options reproduces the run's
    internal states exactly (everything is deterministic), so a timed replay measures the
    controller on its normal path, observers and QP included, without the plant.
    """
    from twmm_wbc.controller import Command, WholeBodyController

    plant = Plant(robot)
    ctrl = WholeBodyController(robot, arm_mode="cog" if cog_mode else "hold", **options)
    plant.reset(state0)
    ctrl.reset(state0)
    if cog_mode:
        x0, z0 = robot.arm_cog(*robot.reduced(state0)).pos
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
        plant.step(tau.tau_w, tau.tau_arm)
    return ctrl, ticks_out


def _replay_case(robot, state0: PhysicalState, quick: bool, cog_mode: bool, **options) -> Case:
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
        task = ctrl.cog_task
        if task is not None and hasattr(task, "status"):
            ctrl.reset(first)
            counts: dict[str, int] = {}
            for meas, cmd in ticks:
                step(meas, cmd)
                counts[task.status] = counts.get(task.status, 0) + 1
            out["qp_status"] = counts
        return out

    return Case(run=run, calls=len(ticks), prepare=prepare, extra=extra)


def _controller_step(ctx: BenchContext, quick: bool) -> Case:
    return _replay_case(ctx.plant.robot, ctx.state0, quick, cog_mode=False)


def _cog_step(solver: str):
    """WholeBodyController.step in arm mode "cog" with the given CoG solver."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        return _replay_case(ctx.plant.robot, ctx.state0, quick, cog_mode=True, cog_solver=solver)

    return make


def _cog_benchmarks() -> list[Benchmark]:
    from twmm_wbc.qp import FAST_BACKENDS, installed_backends

    inst = installed_backends()
    solvers = ["wpi"] + [f"qp-fast:{b}" for b in FAST_BACKENDS if b in inst]
    solvers += [f"qp:{b}" for b in inst]
    return [
        Benchmark(
            f"controller_step_cog_{s.replace(':', '_').replace('-', '_')}",
            f"WholeBodyController.step, arm mode 'cog', CoG solver {s}",
            _cog_step(s),
        )
        for s in solvers
    ]


def _pink_solve_ik(ctx: BenchContext, quick: bool) -> Case | None:
    """The peer: Pink's solve_ik with a ComTask and a PostureTask on the same robot (DAQP)."""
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


def _exp1_setup():
    """exp1's scenario, plant, controller and initial state."""
    from twmm_wbc.controller import WholeBodyController

    from .experiments import build_robots, controller_options
    from .scenario import load_scenario

    sc = load_scenario("exp1")
    plant_robot, ctrl_robot = build_robots(sc)
    plant = Plant(plant_robot, dt=sc.dt)
    ctrl = WholeBodyController(ctrl_robot, **controller_options(sc))
    n = plant_robot.n_arm
    init = PhysicalState(q0=sc.initial["q0"], q=np.array(sc.initial["q"]), dq=np.zeros(n))
    return sc, plant, ctrl, init


def _closed_loop_exp1(ctx: BenchContext, quick: bool) -> Case:
    """Ticks of exp1 in sequence: its command, WholeBodyController.step, Plant.step.

    The rounds continue one run (no reset), so they cover exp1's hold and its CoG sine.
    """
    from .experiments import scenario_command

    sc, plant, ctrl, init = _exp1_setup()
    plant.reset(init)
    ctrl.reset(init)
    command = scenario_command(sc)
    ticks = 100 if quick else 1000
    k0 = [0]
    worst = [0.0]

    def run() -> None:
        step, pstep, dt = ctrl.step, plant.step, plant.dt
        k = k0[0]
        for _ in range(ticks):
            meas = plant.state
            tau = step(meas, command(k * dt))
            pstep(tau.tau_w, tau.tau_arm)
            k += 1
        k0[0] = k
        worst[0] = max(worst[0], abs(plant.state.q0))

    def extra() -> dict:
        return {"dt": plant.dt, "simulated_s": k0[0] * plant.dt, "fallen": bool(ctrl.fallen),
                "max_abs_q0_deg_at_round_ends": math.degrees(worst[0])}  # fmt: skip

    return Case(run=run, calls=ticks, extra=extra)


def _runner_exp1(ctx: BenchContext, quick: bool) -> Case:
    """exp1 through run_closed_loop (the loop of ``twmm run``: sensor, logging, true CoG)."""
    from .experiments import scenario_command
    from .runner import run_closed_loop

    sc, plant, ctrl, init = _exp1_setup()
    duration = 0.2 if quick else 2.0

    def run() -> None:
        run_closed_loop(plant, ctrl, init, duration, scenario_command(sc))

    return Case(run=run, calls=round(duration / sc.dt) + 1, extra=lambda: {"dt": sc.dt})


#: Controller options of the scaling pair. With a diagonal joint DOB (the paper's, cut-off
#: 80 rad/s) an arm of five or more links of this mass split does not balance: the light distal
#: links feel an effective inertia 1/(M^-1)_ii tens of times below M_ii, and the discrete DOB
#: loop goes unstable. Inverse dynamics with a slow DOB on the residual balances both arms.
SCALING_OPTIONS = {"arm_torque": "id", "cutoff_joint": 1.0}


def _cog_step_arm(n: int):
    """The CoG-mode controller step (WPI) with an n-link arm on the same base (scaling)."""

    def make(ctx: BenchContext, quick: bool) -> Case:
        from twmm_wbc.model import robot_from_params
        from twmm_wbc.params import RobotParams

        robot = robot_from_params(RobotParams.with_arm(n))
        q = np.radians([-20, 30, 30, 25, 20, 15, 10, 5, 5, 5][:n]) if n != 3 else ctx.state0.q
        st = PhysicalState(q0=RESET_PITCH, q=q, dq=np.zeros(n))
        return _replay_case(robot, st, quick, cog_mode=True, cog=_knv_gains(n),
                            **SCALING_OPTIONS)  # fmt: skip

    return make


def _knv_gains(n: int):
    from twmm_wbc.cog_task import CoGGains

    return CoGGains(knv=(80.0, *((20.0,) * (n - 1))))


def _pin_all_terms(ctx: BenchContext, quick: bool) -> Case:
    m, d = ctx.plant.robot.model, ctx.plant.robot.data
    q, v = ctx.q, ctx.v
    n = 200 if quick else 2000

    def run() -> None:
        for _ in range(n):
            pin.computeAllTerms(m, d, q, v)

    return Case(run=run, calls=n)


BENCHMARKS: list[Benchmark] = [
    Benchmark(
        "balance_step",
        "the balance layer alone: eq. 33-35 from a VDIP state + BacksteppingBalancer "
        "(eq. 14-36, 44)",
        _balance_step,
    ),
    Benchmark(
        "robot_terms",
        "Robot.terms: reduced M, h, arm CoG + Jacobian + drift (CRBA, RNEA, subtree CoM "
        "Jacobian, once each)",
        _robot_terms,
    ),
    Benchmark(
        "controller_step",
        "WholeBodyController.step: backstepping balance, wheel DOB, arm hold + joint DOB "
        "(a recorded closed-loop run replayed, as for every controller_step_*)",
        _controller_step,
    ),
    *_cog_benchmarks(),
    Benchmark(
        "scaling_cog_wpi_3dof",
        "CoG-mode step (WPI) of the 3-link arm with SCALING_OPTIONS (inverse dynamics + a "
        "1 rad/s joint DOB), the reference of the scaling pair",
        _cog_step_arm(3),
    ),
    Benchmark(
        "scaling_cog_wpi_7dof",
        "the same with a 7-link arm of the same mass and reach on the same base",
        _cog_step_arm(7),
    ),
    Benchmark(
        "pink_solve_ik_daqp",
        "the peer: pink.solve_ik with ComTask + PostureTask on the same robot and solver "
        "(daqp; needs the 'bench' extra, pin-pink)",
        _pink_solve_ik,
    ),
    Benchmark(
        "closed_loop_exp1_tick",
        "one exp1 control tick: the scenario's command, WholeBodyController.step (CoG, WPI), "
        "Plant.step (RK4) at 1 kHz",
        _closed_loop_exp1,
    ),
    Benchmark(
        "runner_exp1_tick",
        "one tick of twmm_wbc.sim.runner.run_closed_loop on exp1: the loop of `twmm run` (sensor, "
        "controller, plant, the per-tick log with the plant's true CoG)",
        _runner_exp1,
    ),
    Benchmark(
        "pin_computeAllTerms",
        "one pin.computeAllTerms(model, data, q, v) on the controller's model (the floor)",
        _pin_all_terms,
    ),
    Benchmark(
        "plant_step",
        "Plant.step, default robot, dt = 1 ms, zero torques, from q0 = 0.01 rad and the Table 4 "
        "arm posture (RK4: 4 ABA on the rolling model)",
        _plant_step,
    ),
    Benchmark(
        "plant_step_constrained",
        "the same with Plant(method='constrained'), the reference formulation (4 RK4 stages of "
        "ABA + M^-1 + the rolling constraint force on the full model)",
        lambda ctx, quick: _plant_step(ctx, quick, "constrained"),
    ),
    Benchmark(
        "pin_aba",
        "one pin.aba(model, data, q, v, tau) on the plant's rolling model (what Plant.step "
        "calls 4 times)",
        _pin_aba,
    ),
    Benchmark(
        "pin_aba_full",
        "one pin.aba(model, data, q, v, tau, WORLD) on the full model (wheels as joints)",
        _pin_aba_full,
    ),
    Benchmark(
        "pin_computeMinverse",
        "one pin.computeMinverse(model, data, q) on the full model",
        _pin_minverse,
    ),
]

#: (numerator, denominator) pairs of benchmark names whose median ratio is reported.
RATIOS: list[tuple[str, str]] = [
    ("plant_step", "pin_aba"),
    ("plant_step_constrained", "plant_step"),
    ("controller_step", "pin_computeAllTerms"),
    ("controller_step_cog_wpi", "pin_computeAllTerms"),
    ("controller_step_cog_wpi", "pink_solve_ik_daqp"),
    ("controller_step_cog_qp_fast_daqp", "pink_solve_ik_daqp"),
    ("scaling_cog_wpi_7dof", "scaling_cog_wpi_3dof"),
    ("controller_step_cog_qp_fast_daqp", "controller_step_cog_wpi"),
    ("controller_step_cog_qp_fast_osqp", "controller_step_cog_wpi"),
    ("balance_step", "pin_computeAllTerms"),
]


# ---------------------------------------------------------------------------------- timing
@dataclass
class Result:
    """Timing of one benchmark; times per call in microseconds."""

    name: str
    description: str
    rounds: int
    calls: int
    per_call_us: list[float] = field(default_factory=list)
    extra: dict = field(default_factory=dict)

    @property
    def median_us(self) -> float:
        return statistics.median(self.per_call_us)

    @property
    def min_us(self) -> float:
        return min(self.per_call_us)

    def as_dict(self) -> dict:
        return {
            "description": self.description,
            "median_us": self.median_us,
            "min_us": self.min_us,
            "rounds": self.rounds,
            "calls_per_round": self.calls,
            "per_call_us": self.per_call_us,
            **self.extra,
        }


def time_interleaved(cases: list[tuple[Benchmark, Case]], rounds: int) -> dict[str, Result]:
    """Time every case over ``rounds`` rounds, round-robin: round k of every benchmark runs
    before round k + 1 of any. A slow spell of the machine (a busy neighbour on a shared host
    lasts seconds) then hits all benchmarks alike, so the ratios between them, which the
    targets are stated in, hold up better than with one benchmark timed after another."""
    clock = time.perf_counter
    results = {}
    for b, case in cases:
        results[b.name] = Result(b.name, b.description, rounds, case.calls)
        case.prepare()
        case.run()  # warm-up (and numba's compilation or cache load)
    for _ in range(rounds):
        for b, case in cases:
            case.prepare()
            t0 = clock()
            case.run()
            elapsed = clock() - t0
            results[b.name].per_call_us.append(1e6 * elapsed / case.calls)
    for b, case in cases:
        if case.extra is not None:
            results[b.name].extra = case.extra()
    return results


def _versions() -> dict:
    import twmm_wbc

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pin.__version__,
        "twmm_wbc": twmm_wbc.__version__,
    }


def run(
    quick: bool = False,
    rounds: int | None = None,
    benchmarks: Sequence[Benchmark] | None = None,
) -> dict:
    """Run the benchmarks and return the report (the dict that ``--json`` writes)."""
    rounds = (3 if quick else 20) if rounds is None else rounds
    if not isinstance(rounds, int) or isinstance(rounds, bool) or rounds < 1:
        raise TwmmInputError(f"rounds: must be an integer >= 1, got {rounds!r}")
    ctx = BenchContext.default()
    cases = []
    skipped = {}
    for b in BENCHMARKS if benchmarks is None else benchmarks:
        case = b.make(ctx, quick)
        if case is None:  # an optional peer that is not installed
            skipped[b.name] = b.description
            continue
        cases.append((b, case))
    results = time_interleaved(cases, rounds)
    ratios = {
        f"{a}/{b}": results[a].median_us / results[b].median_us
        for a, b in RATIOS
        if a in results and b in results
    }
    report = {
        "quick": quick,
        "rounds": rounds,
        "benchmarks": {k: r.as_dict() for k, r in results.items()},
        "ratios_of_medians": ratios,
        "skipped": skipped,
        "versions": _versions(),
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(),
            "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
        },
    }
    if "plant_step" in results:
        dt = results["plant_step"].extra.get("dt", 1e-3)
        report["plant_real_time_factor"] = dt / (1e-6 * results["plant_step"].median_us)
    if "closed_loop_exp1_tick" in results:
        dt = results["closed_loop_exp1_tick"].extra.get("dt", 1e-3)
        tick = 1e-6 * results["closed_loop_exp1_tick"].median_us
        report["closed_loop_real_time_factor"] = dt / tick
    if "runner_exp1_tick" in results:
        dt = results["runner_exp1_tick"].extra.get("dt", 1e-3)
        report["runner_real_time_factor"] = dt / (1e-6 * results["runner_exp1_tick"].median_us)
    return report


def _is_controller(name: str) -> bool:
    return name.startswith(("controller_step", "scaling_"))


def _floor_of(name: str) -> str | None:
    """The Pinocchio reference a benchmark is compared with in the table: pin.aba for the
    plant, pin.computeAllTerms for the controller and the closed loop."""
    if name.startswith("plant_step"):
        return "pin_aba"
    if _is_controller(name) or name.startswith(("closed_loop", "runner", "robot_terms")):
        return "pin_computeAllTerms"
    return None


def format_report(report: dict) -> str:
    """The report as an aligned text table."""
    header = ("benchmark", "median [us]", "min [us]", "x floor", "x Pink", "rounds x calls")
    benches = report["benchmarks"]

    def ratio(name: str, ref: str | None) -> str:
        if ref is None or ref not in benches or name == ref:
            return ""
        return f"{benches[name]['median_us'] / benches[ref]['median_us']:.2f}"

    rows = [
        (
            name,
            f"{b['median_us']:.2f}",
            f"{b['min_us']:.2f}",
            ratio(name, _floor_of(name)),
            ratio(name, "pink_solve_ik_daqp" if _is_controller(name) else None),
            f"{b['rounds']} x {b['calls_per_round']}",
        )
        for name, b in benches.items()
    ]
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w)
            for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    v = report["versions"]
    out = [
        f"twmm bench{' (quick)' if report['quick'] else ''}: python {v['python']}, "
        f"numpy {v['numpy']}, pinocchio {v['pinocchio']}, twmm_wbc {v['twmm_wbc']}",
        "",
        line(header),
        "  ".join("-" * w for w in widths),
        *(line(r) for r in rows),
        "",
    ]
    out.append("x floor: median / pin.aba (plant) or / pin.computeAllTerms (the rest); x Pink: "
               "median / pink_solve_ik_daqp")  # fmt: skip
    for key, value in report["ratios_of_medians"].items():
        out.append(f"ratio {key.replace('/', ' / ')} (medians): {value:.2f}")
    if "plant_real_time_factor" in report:
        ps = report["benchmarks"]["plant_step"]
        out.append(
            f"plant: {report['plant_real_time_factor']:.1f}x real time at dt = "
            f"{1e3 * ps['dt']:g} ms; max sub-steps per step {ps['max_substeps']}"
        )
    if "closed_loop_real_time_factor" in report:
        out.append(
            f"closed loop (exp1, controller + RK4 plant): "
            f"{report['closed_loop_real_time_factor']:.1f}x real time"
        )
    if "runner_real_time_factor" in report:
        out.append(
            f"run_closed_loop (exp1, with sensor and per-tick log): "
            f"{report['runner_real_time_factor']:.1f}x real time"
        )
    for name in report.get("skipped", {}):
        out.append(f"skipped {name}: not installed (pip install -e '.[bench]')")
    out.append("")
    out.extend(f"{name}: {b['description']}" for name, b in report["benchmarks"].items())
    return "\n".join(out)


def write_json(report: dict, path: str | os.PathLike) -> None:
    """Write ``report`` to ``path`` atomically (a temporary file, then a rename)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(report, fh, indent=2)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
