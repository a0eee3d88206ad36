"""The list of benchmarks behind ``twmm bench``, in the order of the report.

Add a benchmark (controller step, CoG task, ...) by writing its factory in the module of its
layer, for every robot: :mod:`.cases_controller`, :mod:`.cases_loop` or :mod:`.cases_plant`,
and appending a :class:`~.framework.Benchmark` to :data:`BENCHMARKS`. The numbers are for
people: nothing here asserts a time.
"""

from __future__ import annotations

from twmm_wbc.control.inertial_estimation import InertialRLSConfig

from . import cases_controller as ctl
from . import cases_loop as loop
from . import cases_plant as plant
from .framework import Benchmark


def _cog_benchmarks() -> list[Benchmark]:
    """One controller_step_cog_* entry per CoG solver that can run here."""
    return [
        Benchmark(
            f"controller_step_cog_{s.replace(':', '_').replace('-', '_')}",
            f"Controller.step, arm mode 'cog', CoG solver {s}",
            ctl.cog_step(s),
        )
        for s in ctl.cog_solvers()
    ]


BENCHMARKS: list[Benchmark] = [
    Benchmark(
        "balance_step",
        "the balance layer alone: the VDIP pitch model (eq. 33-35) from the tick's terms + "
        "BacksteppingBalancer (eq. 14-36, 44)",
        ctl.balance_step,
    ),
    Benchmark(
        "robot_terms",
        "PlanarRobot.terms: reduced M, h, arm CoG + Jacobian + drift (CRBA, RNEA, subtree CoM "
        "Jacobian, once each)",
        ctl.robot_terms,
    ),
    Benchmark(
        "controller_step",
        "Controller.step: backstepping balance, wheel DOB, arm hold + joint DOB "
        "(a recorded closed-loop run replayed, as for every controller_step_*)",
        ctl.controller_step,
    ),
    *_cog_benchmarks(),
    Benchmark(
        "controller_step_cog_payload_rls",
        "Controller.step, arm mode 'cog' (WPI), with the payload estimator "
        "'payload-rls' (its cost: the difference to controller_step_cog_wpi)",
        ctl.controller_step_payload,
    ),
    Benchmark(
        "controller_step_cog_inertial_rls",
        "Controller.step, arm mode 'cog' (WPI), with the inertial estimator "
        "'inertial-rls' (its cost: the difference to controller_step_cog_wpi)",
        ctl.controller_step_inertial,
    ),
    Benchmark(
        "scaling_cog_wpi_3dof",
        "CoG-mode step (WPI) of the 3-link arm with SCALING_OPTIONS (inverse dynamics + a "
        "1 rad/s joint DOB), the reference of the scaling pair",
        ctl.cog_step_arm(3),
    ),
    Benchmark(
        "scaling_cog_wpi_7dof",
        "the same with a 7-link arm of the same mass and reach on the same base",
        ctl.cog_step_arm(7),
    ),
    Benchmark(
        "pink_solve_ik_daqp",
        "the peer: pink.solve_ik with ComTask + PostureTask on the same robot and solver "
        "(daqp; needs the 'bench' extra, pin-pink)",
        ctl.pink_solve_ik,
    ),
    Benchmark(
        "closed_loop_exp1_tick",
        "one exp1 control tick: the scenario's command, Controller.step (CoG, WPI), "
        "Plant.step (RK4) at 1 kHz",
        loop.closed_loop_exp1,
    ),
    Benchmark(
        "runner_exp1_tick",
        "one tick of twmm_wbc.sim.run.runner.run (a ControllerDriver) on exp1: the loop of "
        "`twmm run` (sensor, controller, plant, the per-tick log with the plant's true CoG)",
        loop.runner_exp1,
    ),
    Benchmark(
        "pin_computeAllTerms",
        "one pin.computeAllTerms(model, data, q, v) on the controller's model (the floor)",
        ctl.pin_all_terms,
    ),
    Benchmark(
        "plant_step",
        "Plant.step, default robot, dt = 1 ms, zero torques, from q0 = 0.01 rad and the Table 4 "
        "arm posture (RK4: 4 ABA on the rolling model)",
        plant.plant_step,
    ),
    Benchmark(
        "plant_step_at_stop",
        "Plant.step with joint 1 held on its upper stop by its limit torque (the joint stops' "
        "slower path: RK4 with the holding constraint torque, in Python)",
        plant.plant_step_at_stop,
    ),
    Benchmark(
        "plant_step_constrained",
        "the same with Plant(method='constrained'), the reference formulation (4 RK4 stages of "
        "ABA + M^-1 + the rolling constraint force on the full model)",
        plant.plant_step_constrained,
    ),
    Benchmark(
        "pin_aba",
        "one pin.aba(model, data, q, v, tau) on the plant's rolling model (what Plant.step "
        "calls 4 times)",
        plant.pin_aba,
    ),
    Benchmark(
        "pin_aba_full",
        "one pin.aba(model, data, q, v, tau, WORLD) on the full model (wheels as joints)",
        plant.pin_aba_full,
    ),
    Benchmark(
        "pin_computeMinverse",
        "one pin.computeMinverse(model, data, q) on the full model",
        plant.pin_minverse,
    ),
    *(
        entry
        for robot in ("paper", "panda", "z1")
        for entry in (
            Benchmark(
                f"plant3d_step_{robot}",
                f"Plant3D.step, robot {robot!r}, dt = 1 ms, zero torques, near its static "
                "balance (RK4: 4 x CRBA + RNEA on the full model, and the ground forces: one "
                "RNEA on the free-flyer twin)",
                plant.plant3d_step(robot),
            ),
            Benchmark(
                f"pin_aba_3d_{robot}",
                f"one pin.aba on the 3D plant's full model of {robot!r}",
                plant.pin_aba_3d(robot),
            ),
        )
    ),
    *(
        Benchmark(
            f"mujoco_step_{robot}",
            f"MujocoPlant.step, robot {robot!r}, dt = 1 ms (two MuJoCo steps of 0.5 ms), zero "
            "torques, from plant3d_step's start (the wheels' contact forces from MuJoCo); "
            "skipped without mujoco",
            plant.mujoco_step(robot),
        )
        for robot in ("paper", "z1")
    ),
    *(
        Benchmark(
            f"controller3d_step_{robot}",
            f"Controller.step, robot {robot!r}, replaying a closed-loop run "
            "driving at 0.5 m/s and turning at 0.33 rad/s with the CoG held (CoG task, "
            "inverse-dynamics arm torques: CRBA + RNEA + the arm CoG terms per tick)",
            ctl.controller3d_step(robot),
        )
        for robot in ("paper", "z1", "panda")
    ),
    *(
        Benchmark(
            f"controller3d_step_{robot}_ee",
            f"as controller3d_step_{robot}, with an end-effector position target below the "
            "CoG task (its terms and the null-space correction per tick)",
            ctl.controller3d_step(robot, ee=True),
        )
        for robot in ("z1", "panda")
    ),
    Benchmark(
        "controller3d_step_z1_no_estimator",
        "as controller3d_step_z1, without an estimator (estimator=None)",
        ctl.controller3d_step("z1", options=(("estimator", None),)),
    ),
    Benchmark(
        "controller3d_step_z1_inertial_rls",
        "as controller3d_step_z1, with the inertial estimator 'inertial-rls' learning from its "
        "first window (learn_after = 0: the replay's 10 windows are all updates; issue 25: "
        "its cost is the ratio to controller3d_step_z1_no_estimator)",
        ctl.controller3d_step(
            "z1",
            options=(
                ("estimator", "inertial-rls"),
                ("inertial_rls", InertialRLSConfig(learn_after=0)),
            ),
        ),
    ),
    Benchmark(
        "pink_solve_ik_daqp_z1",
        "Pink's solve_ik (ComTask + FrameTask on the end effector + PostureTask, DAQP) on the "
        "Z1's 3D model",
        ctl.pink_solve_ik_3d("z1"),
    ),
    Benchmark(
        "closed_loop3d_tick_z1",
        "one closed-loop tick of the Z1 in 3D: Controller.step + Plant3D.step",
        loop.closed_loop3d_tick("z1"),
    ),
    Benchmark(
        "runner3d_tick_z1",
        "one tick of twmm_wbc.sim.run.runner.run (a PolicyDriver) on closed_loop3d_tick_z1's "
        "loop, through the 3D controller's ControlPolicy3D (its command, the per-tick log "
        "and its columns)",
        loop.runner3d_tick("z1"),
    ),
]
