"""Arm task ``"hold"``: keep a joint posture with a joint-space PD (the paper's experiment 2).

q_ddot_ref = kp (q_cmd - q) - kv q_dot per arm joint; the posture is the measured one at reset
unless the command gives ``q_arm``. The pitch entry is 0 (the posture task does not move it).
"""

from __future__ import annotations

import numpy as np

from .interfaces import ArmTask
from .jit import kernel
from .registry import register_arm_task
from .validation import as_vector, positive


@kernel
def hold_reference(kp, kv, q_cmd, qr, vr, out):
    """out[1 + i] = kp (q_cmd[i] - q_i) - kv dq_i over the arm; out[0] (the pitch) = 0."""
    out[0] = 0.0
    for i in range(q_cmd.shape[0]):
        out[1 + i] = kp * (q_cmd[i] - qr[2 + i]) - kv * vr[2 + i]


@register_arm_task("hold")
class JointHold(ArmTask):
    """Hold the arm's joint posture (the one at reset, or the command's ``q_arm``).

    Args:
        n_arm: number of arm joints; kp [1/s^2], kv [1/s]: the joint-space PD.
    """

    command_fields = frozenset({"q_arm"})
    #: it works on the reduced state alone: on a 3D robot, that of its sagittal view
    robots = ("planar", "spatial")
    reads_terms = False  # the reduced state alone

    def __init__(self, n_arm: int, kp: float = 225.0, kv: float = 30.0):
        self.n_arm = n_arm
        self.kp = positive("arm_kp", kp)
        self.kv = positive("arm_kv", kv)
        self.posture = np.zeros(n_arm)
        self._out = np.zeros(1 + n_arm)

    @classmethod
    def from_config(cls, robot, config) -> JointHold:
        return cls(robot.n_arm, config.arm_kp, config.arm_kv)

    def reset(self, terms, meas) -> None:
        """Hold the measured posture."""
        self.posture[:] = meas.q

    def accelerations(self, terms, qr, vr, cmd) -> np.ndarray:
        q_cmd = self.posture if cmd.q_arm is None else as_vector("command.q_arm", cmd.q_arm,
                                                                  self.n_arm)  # fmt: skip
        hold_reference(self.kp, self.kv, q_cmd, qr, vr, self._out)
        return self._out
