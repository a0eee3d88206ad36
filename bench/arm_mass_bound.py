"""What an estimator could reach on the Z1 model-errors study if it knew what the torques tell.

The study (``examples/sweeps/model-errors-z1.toml``) scores the true arm CoG, and the arm's
mass against the body's is a direction no torque sees (``twmm_wbc.robot.identifiability``).
Two measurements, printed as Markdown tables (docs/inertial-estimation.md, "What no estimator
can know"):

1. Closed loops on the study's plants (each plant once, no estimator), the controller told
   (a) the plant itself, and (b) everything its dynamics tell, exactly: the plant moved to the
   shipped robot's arm mass by ``with_arm_mass`` (the same torques in every state); both with
   the plant's payload. The true CoG x RMS after 3 s, per pitch sensor.
2. The best arm mass that a regression (linear, then quadratic) finds from what the torques
   tell, given without noise: the static torques' identifiable combinations, then the mass
   that the wheel row's acceleration term weighs too (the wheels' with their rotors'
   inertia), then that with the wheels' mass known; over plants drawn as the study draws them,
   and with the body's CoM less well known than the study's plants have it. The share of
   plants whose arm CoG that leaves within 3 mm.

    python bench/arm_mass_bound.py [--workers 2] [--draws 40000]
"""

from __future__ import annotations

import argparse
import copy
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pinocchio as pin
from tqdm import tqdm

from twmm_wbc.robot.identifiability import with_arm_mass
from twmm_wbc.sim.run.experiments import run_scenario
from twmm_wbc.sim.run.plant3d_setup import built_robot
from twmm_wbc.sim.scenario.parse import parse_scenario
from twmm_wbc.sim.scenario.robots import load_robot3d
from twmm_wbc.sim.sweep.spec import expand, load_spec

STUDY = "examples/sweeps/model-errors-z1.toml"
#: the acceptance's bound on the CoG x RMS after 3 s [mm]
LIMIT = 3.0
#: what the controller is told, and its label
TOLD = {"plant": "the plant", "dynamics": "all its torques tell"}


def _payload(sc) -> float:
    """The load the point's plant carries from t = 0 [kg]."""
    return sc.payload + sum(e.mass for e in sc.payloads)


def closed_loop(job: tuple) -> tuple[str, bool, float, str, float]:
    """One plant, the controller told ``job[1]``: (told, noisy pitch, true CoG x RMS after
    3 s [mm], status, the arm's relative mass error the controller keeps)."""
    point, told = job
    data = copy.deepcopy(point.scenario)
    data.setdefault("controller", {})["estimator"] = "none"
    sc = parse_scenario(data, "arm-mass-bound")
    robot, shipped = built_robot(sc), load_robot3d(sc.robot).arm_mass
    m_arm = robot.arm_mass + _payload(sc)
    split = (shipped - robot.arm_mass) / m_arm
    if told == "dynamics":
        robot = with_arm_mass(robot, shipped)
    robot.set_payload(_payload(sc))
    res = run_scenario(sc, controller_robot=robot, keep_rows=0)
    rms = res.metrics["control"]["cog_x_err_rms_after3_mm"]
    return told, bool(point.params.get("sensors")), rms, res.log.status, split


def closed_loops(points: list, workers: int) -> list:
    jobs = [(p, told) for told in TOLD for p in points]
    with ProcessPoolExecutor(workers) as pool:
        out = list(tqdm(pool.map(closed_loop, jobs), total=len(jobs), desc="closed loops"))
    print("| controller told | pitch sensor | runs | median | max | under 3 mm |")
    print("|---|---|---|---|---|---|")
    for told, label in TOLD.items():
        for noisy, sensor in ((False, "exact"), (True, "60 Hz, 0.1 deg"), (None, "all")):
            e = np.array([r[2] for r in out if r[0] == told and noisy in (None, r[1])])
            print(f"| {label} | {sensor} | {len(e)} | {np.median(e):.2f} mm | {e.max():.2f} mm "
                  f"| {100 * np.mean(e < LIMIT):.1f} % |")  # fmt: skip
    print("\nstatuses:", ", ".join(sorted({r[3] for r in out})))
    return out


def static_regressor(robot, scenario: dict, every: int = 60) -> np.ndarray:
    """The static torque regressor's pitch and arm rows at every ``every``-th posture of the
    nominal run of ``scenario``, on the body's and the arm links' (mass, first moment)
    columns (Pinocchio's ``computeJointTorqueRegressor``)."""
    log = run_scenario(parse_scenario(scenario), keep_rows=None).log
    m = robot.model
    data = m.createData()
    keys = ["x", "y", "psi", "q0", "theta_r", "theta_l"]
    keys += [f"q{i}" for i in range(1, robot.n_arm + 1)]
    bodies = (robot.pitch_id, *robot.arm_ids)
    cols = [10 * (j - 1) + k for j in bodies for k in range(4)]
    rows = [m.joints[j].idx_v for j in bodies]
    zero = np.zeros(m.nv)
    blocks = []
    for i in range(0, len(log["t"]), every):
        c = np.array([log[k][i] for k in keys])
        y = pin.computeJointTorqueRegressor(m, data, robot.q_pin(c), zero, zero)
        blocks.append(y[rows][:, cols])
    return np.vstack(blocks)


def draw(robot, rng, n: int, body_com: float = 0.0, free_link_coms: bool = False):
    """``n`` plants drawn as the study draws them: masses x U(0.8, 1.2) (the body's, the
    wheels', each link's), each link's CoM x U(0.8, 1.2) along its direction, a payload
    U(0, 0.5) kg at the ee frame; then the body's CoM moved by U(-body_com, body_com) [m] in x
    and z, or (``free_link_coms``) each link's CoM moved by U(-0.2, 0.2) x its distance from
    its joint in every direction instead.

    Returns:
        (the body's and the links' (mass, first moment) [kg, kg m], n x 4(1 + n_arm); the
        arm's mass with the payload [kg]; what the wheel row's acceleration term weighs [kg]:
        the body, the arm and the payload, and the wheels with their rotors' inertia)
    """
    m = robot.model
    bodies = (robot.pitch_id, *robot.arm_ids)
    mass = np.array([m.inertias[j].mass for j in bodies])
    com = np.array([m.inertias[j].lever for j in bodies])
    masses = rng.uniform(0.8, 1.2, (n, len(bodies))) * mass
    scale = rng.uniform(0.8, 1.2, (n, len(bodies), 1))
    scale[:, 0] = 1.0  # the study keeps the body's CoM
    coms = scale * com
    if free_link_coms:
        spread = np.linalg.norm(com[1:], axis=1)[None, :, None]
        coms[:, 1:] = com[1:] + rng.uniform(-0.2, 0.2, (n, len(bodies) - 1, 3)) * spread
    if body_com:
        coms[:, 0, [0, 2]] += rng.uniform(-body_com, body_com, (n, 2))
    theta = np.concatenate((masses[:, :, None], masses[:, :, None] * coms), axis=2)
    payload = rng.uniform(0.0, 0.5, n)
    theta[:, -1] += payload[:, None] * np.concatenate(([1.0], robot.payload_point()))
    m_arm = masses[:, 1:].sum(axis=1) + payload
    wheels = rng.uniform(0.8, 1.2, n) * robot.wheel_mass
    rotor = sum(m.inertias[j].inertia[1, 1] for j in robot.wheel_ids) / robot.R**2
    rolling = masses[:, 0] + m_arm + wheels * (1.0 + rotor / robot.wheel_mass)
    return theta.reshape(n, -1), m_arm, rolling


def regression_share(robot, rows: np.ndarray, lever: float, draws: int, wheel_row: str,
                     **prior) -> tuple[float, float]:  # fmt: skip
    """The best of a linear and a quadratic regression of the arm's mass on the identifiable
    combinations (``rows``' row space, singular values over 1e-3 of the largest), all given
    without noise, fitted on 3/4 of ``draws`` plants and scored on the rest: the relative
    error's spread [%] and the share of plants whose arm CoG it leaves within :data:`LIMIT`
    (``lever`` [mm] x the error) [%]. ``wheel_row``: ``"none"`` (the static torques alone),
    ``"drawn"`` (and the mass the wheel row's acceleration term weighs, the wheels' mass as
    the study draws it), ``"wheels known"`` (that, less the wheels')."""
    _, s, vt = np.linalg.svd(rows, full_matrices=False)
    seen = vt[s > 1e-3 * s[0]]
    rng = np.random.default_rng(2)
    theta, m_arm, rolling = draw(robot, rng, draws, **prior)
    z = theta @ seen.T
    if wheel_row != "none":
        known = theta[:, 0] + m_arm if wheel_row == "wheels known" else rolling
        z = np.column_stack((z, known))
    z = (z - z.mean(0)) / z.std(0)
    fit = 3 * draws // 4
    best = None
    for quadratic in (False, True):
        feats = [np.ones(draws), *z.T]
        if quadratic:
            feats += [z[:, i] * z[:, j] for i in range(z.shape[1]) for j in range(i, z.shape[1])]
        a = np.column_stack(feats)
        w, *_ = np.linalg.lstsq(a[:fit], m_arm[:fit], rcond=None)
        err = (a[fit:] @ w - m_arm[fit:]) / m_arm[fit:]
        if best is None or err.std() < best.std():
            best = err
    return 100 * best.std(), 100 * np.mean(lever * np.abs(best) < LIMIT)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=2, help="processes for the closed loops")
    ap.add_argument("--draws", type=int, default=40000, help="plants drawn for the regression")
    ap.add_argument("--study", default=STUDY, help="the sweep spec (default: %(default)s)")
    args = ap.parse_args()
    spec = load_spec(args.study)
    first = next(expand(spec)).params["controller.estimator"]
    points = [
        p for p in expand(spec) if p.params["controller.estimator"] == first
    ]  # each plant once
    out = closed_loops(points, args.workers)
    exact = [r for r in out if r[0] == "dynamics" and not r[1]]
    lever = float(np.median([r[2] / abs(r[4]) for r in exact]))
    print(
        f"\nthe arm CoG's lever on the split (median of error / |dM/M|, exact sensor): "
        f"{lever:.0f} mm\n"
    )
    robot = load_robot3d(spec.base["robot"])
    base = copy.deepcopy(spec.base)
    base.setdefault("controller", {})["estimator"] = "none"
    rows = static_regressor(robot, base)
    priors = (("the study's (exact)", {}), ("+-0.5 mm", {"body_com": 5e-4}),
              ("+-3 mm", {"body_com": 3e-3}))  # fmt: skip
    print("arm CoG within 3 mm (the arm mass's error), by the body CoM's prior:\n")
    print("| what is known, without noise | " + " | ".join(p for p, _ in priors) + " |")
    print("|---|" + "---|" * len(priors))
    known = (("the static torques' combinations", "none"),
             ("and the wheel row's mass (the wheels' as drawn)", "drawn"),
             ("and the wheel row's mass, the wheels' mass known", "wheels known"))  # fmt: skip
    for label, row in known:
        cells = [regression_share(robot, rows, lever, args.draws, row, **p) for _, p in priors]
        print(f"| {label} | " + " | ".join(f"{s:.1f} % ({e:.2f} %)" for e, s in cells) + " |")
    e, s = regression_share(robot, rows, lever, args.draws, "wheels known", free_link_coms=True)
    print(
        f"\nthe links' CoMs free (+-20 % in x, y, z), the wheels' mass known: {s:.1f} % ({e:.2f} %)"
    )


if __name__ == "__main__":
    main()
