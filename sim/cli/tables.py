"""The text of the ``twmm model`` reports, for every robot: aligned tables and fixed decimals."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["STATIC_PITCH_LABEL", "fixed", "format_model_report", "format_spatial_report",
           "format_table"]  # fmt: skip

#: Label of the static-equilibrium pitch in the text and the JSON of ``twmm model``.
STATIC_PITCH_LABEL = "static-equilibrium pitch (wheel torque 0, arm held)"


def format_table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> str:
    """Rows of strings as aligned columns under a header and a rule."""
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):
        return "  ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(header), rule, *(line(r) for r in rows)])


def fixed(x: float, digits: int) -> str:
    """``x`` with ``digits`` decimals, without a "-0.000" for values that round to zero."""
    return f"{round(x, digits) + 0.0:.{digits}f}"


def format_model_report(rep: dict) -> str:
    """The human-readable text of ``twmm model``.

    Args:
        rep: a report of :func:`model_report`.
    """
    rows = [(p["name"], f"{p['value']:.6g}", p["unit"]) for p in rep["parameters"]]
    post = rep["posture"]
    names = ", ".join(f"q{i}" for i in range(1, rep["n_arm"] + 1))
    angles = ", ".join(f"{v:g}" for v in post["q_arm_deg"])
    com, arm, pitch = rep["com_world_mm"], rep["arm_cog_mm"], rep["static_equilibrium_pitch"]
    summary = [
        ("total mass", f"{rep['total_mass_kg']:.6g} kg"),
        (
            "whole-robot CoG (world x, z)",
            f"x = {fixed(com['x'], 3)} mm, z = {fixed(com['z'], 3)} mm",
        ),
        (
            "arm CoG (vehicle frame x_cog, z_cog)",
            f"x = {fixed(arm['x_cog'], 3)} mm, z = {fixed(arm['z_cog'], 3)} mm",
        ),
        (pitch["label"], f"{fixed(pitch['deg'], 4)} deg"),
    ]
    width = max(len(k) for k, _ in summary) + 1
    out = [
        f"robot: {rep['urdf']} ({rep['n_arm']} arm joints: {', '.join(rep['arm_joints'])})",
        "",
        format_table(rows, ("parameter", "value", "unit")),
        "",
        f"posture ({post['source']}): {names} = {angles} deg; q0 = 0, theta_w = 0",
        *(f"{(k + ':').ljust(width)} {v}" for k, v in summary),
    ]
    return "\n".join(out)


def _value_text(value: float | list[float]) -> str:
    """A base parameter's value for people: ``0.2``, or ``0.3 x 0.4 x 0.5`` for sizes."""
    if isinstance(value, list):
        return " x ".join(f"{v:g}" for v in value)
    return f"{value:g}"


def format_spatial_report(rep: dict) -> str:
    """The human-readable text of ``twmm model --robot NAME``."""
    base = [(p["name"], _value_text(p["value"]), p["unit"]) for p in rep["base"]]
    joints = [
        (f"q{i}", j["name"], f"[{fixed(j['lower_deg'], 1)}, {fixed(j['upper_deg'], 1)}]",
         f"{j['effort_Nm']:g}", f"{j['velocity_rad_s']:g}")
        for i, j in enumerate(rep["arm_joints"], start=1)
    ]  # fmt: skip
    com, pitch = rep["com_vehicle_mm"], rep["static_equilibrium_pitch"]
    angles = ", ".join(f"{v:g}" for v in rep["posture"]["q_arm_deg"])
    rule = (f"1.5 x {rep['lean_recovery_torque_Nm']:.2f} N m rounded up = "
            f"{rep['sized_wheel_torque_limit_Nm']} N m")  # fmt: skip
    if not rep["sizing_rule_applies"]:
        rule = f"not applied (the URDF's own limit); it would give {rule}"
    summary = [
        ("body (with the arm's base link), wheels, arm mass",
         f"{rep['body_mass_kg']:.4g}, {rep['wheel_mass_kg']:.4g}, {rep['arm_mass_kg']:.4g} kg"),
        ("total mass", f"{rep['total_mass_kg']:.4g} kg"),
        ("whole-robot CoG (vehicle frame, q0 = 0)",
         f"x = {fixed(com['x'], 2)} mm, y = {fixed(com['y'], 2)} mm, "
         f"z = {fixed(com['z'], 2)} mm"),
        (pitch["label"], f"{fixed(pitch['deg'], 4)} deg"),
        ("wheel torque limit (each)", f"{rep['wheel_torque_limit_Nm']:g} N m"),
        ("lean-recovery torque (each, 30 deg)", f"{rep['lean_recovery_torque_Nm']:.2f} N m"),
        ("sizing rule", rule),
    ]  # fmt: skip
    note = f"sizing rule of the presets: {rep['sizing_rule']}"
    width = max(len(k) for k, _ in summary) + 1
    return "\n".join([
        f"robot: {rep['robot']} ({rep['source']}; {rep['n_arm']} arm joints)",
        "",
        format_table(base, ("base parameter", "value", "unit")),
        "",
        format_table(joints, ("joint", "name", "limits [deg]", "effort [N m]", "rate [rad/s]")),
        "",
        f"posture ({rep['posture']['source']}): q1..q{rep['n_arm']} = {angles} deg; q0 = 0",
        *(f"{(k + ':').ljust(width)} {v}" for k, v in summary),
        note,
    ])  # fmt: skip
