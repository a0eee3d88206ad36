"""Arm task ``"hold"``: keep a joint posture with a joint-space PD (the paper's experiment 2).

q_ddot_ref = kp (q_cmd - q) - kv q_dot per arm joint; the posture is the measured one at reset
unless the command gives ``q_arm``. The pitch entry is 0 (the posture task does not move it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..compiled.jit import kernel
from ..compiled.packed import KeptArrays, kept_arrays
from ..validation import as_vector, positive
from .interfaces import ArmTask
from .registry import register_arm_task

if TYPE_CHECKING:  # pragma: no cover
    from ..robot.terms import SagittalTerms


@kernel
def hold_reference(kp, kv, q_cmd, qr, vr, out):
    """out[1 + i] = kp (q_cmd[i] - q_i) - kv dq_i over the arm; out[0] (the pitch) = 0."""
    out[0] = 0.0
    for i in range(q_cmd.shape[0]):
        out[1 + i] = kp * (q_cmd[i] - qr[2 + i]) - kv * vr[2 + i]


@register_arm_task("hold")
class JointHold(ArmTask, KeptArrays):
    """Hold the arm's joint posture (the one at reset, or the command's ``q_arm``).

    Args:
        n_arm: number of arm joints; kp [1/s^2], kv [1/s]: the joint-space PD.
    """

    #: the arrays a compiled tick keeps in its buffer
    # (:class:`~twmm_wbc.compiled.packed.KeptArrays`): : the gains (kp, kv), the held posture and
    # the accelerations over (q0, arm)
    KEPT = kept_arrays(gains="_gains", posture="posture", out="_out")

    command_fields = frozenset({"q_arm"})
    #: it works on the reduced state alone: on a 3D robot, that of its sagittal view
    robots = ("planar", "spatial")
    reads_terms = False  # the reduced state alone

    def __init__(self, n_arm: int, kp: float = 225.0, kv: float = 30.0):
        self.n_arm = n_arm
        self._gains = np.array([positive("arm_kp", kp), positive("arm_kv", kv)])
        self.posture = np.zeros(n_arm)
        self._out = np.zeros(1 + n_arm)

    @property
    def kp(self) -> float:
        """The PD's stiffness [1/s^2]."""
        return float(self._gains[0])

    @property
    def kv(self) -> float:
        """The PD's damping [1/s]."""
        return float(self._gains[1])

    @classmethod
    def from_config(cls, robot, config) -> JointHold:
        return cls(robot.n_arm, config.arm_kp, config.arm_kv)

    def reset(self, terms: SagittalTerms, meas) -> None:
        """Hold the measured posture (``terms``, the sagittal view's, is not read)."""
        self.posture[:] = meas.q

    def command(self, cmd) -> np.ndarray:
        """The posture to hold this tick [rad]: the command's ``q_arm`` (checked) or the held
        one."""
        if cmd.q_arm is None:
            return self.posture
        return as_vector("command.q_arm", cmd.q_arm, self.n_arm)

    def accelerations(self, terms: SagittalTerms, qr, vr, cmd) -> np.ndarray:
        """The accelerations towards the held posture at the reduced state ``qr``, ``vr``
        (``terms``, the sagittal view's, is not read: :attr:`reads_terms` is False)."""
        g = self._gains
        hold_reference(g[0], g[1], self.command(cmd), qr, vr, self._out)
        return self._out
