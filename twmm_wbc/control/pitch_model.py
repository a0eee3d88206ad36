"""Where the pitch dynamics of a tick come from: q0_ddot = gamma - beta qw_ddot - eta (eq. 32).

``"vdip"`` is the paper's: the VDIP's eq. 33-35 with the arm lumped into one virtual link.
``"model"`` is exact: from the rows theta_w and q0 of the reduced Pinocchio dynamics, where the
motor torque cancels because it reacts on the body; it includes the wheels' inertia and the
motor's reaction, which the VDIP leaves out (beta about 1.16 instead of the VDIP's 1.43 for the
paper's robot; see docs/paper-notes.md).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..compiled.packed import KeptArrays, kept_arrays
from ..robot.vdip import vdip_pitch_model
from .interfaces import PitchModelSource
from .observers import wheel_nominal_inertia
from .registry import register_pitch_model

if TYPE_CHECKING:  # pragma: no cover
    from ..robot.terms import SagittalTerms


@register_pitch_model("vdip")
class VDIPPitchModel(KeptArrays, PitchModelSource):
    """The paper's VDIP pitch model (eq. 33-35), eta from the arm's commanded accelerations."""

    needs_dynamics = False
    #: the arrays a compiled tick keeps in its buffer
    # (:class:`~twmm_wbc.compiled.packed.KeptArrays`)
    KEPT = kept_arrays(params="_params", J_qd="_J_qd")

    def __init__(self, robot):
        self._params = np.array([robot.l0, robot.body_mass, robot.gravity, robot.R])
        self._J_qd = np.zeros(1 + robot.n_arm)
        self._vr = None  # the reduced rates the last terms came with, and the view of dq
        self._dq = None

    @classmethod
    def from_config(cls, robot, config) -> VDIPPitchModel:
        return cls(robot)

    def compute(self, terms: SagittalTerms, q0: float, ddq_arm: np.ndarray,
                out: np.ndarray) -> None:  # fmt: skip
        cog = terms.cog
        if terms.vr is not self._vr:  # the controller refills one buffer: slice it once
            self._vr, self._dq = terms.vr, terms.vr[1:]
        vdip_pitch_model(self._params, cog.mass, q0, cog.pos, cog.J, self._dq, ddq_arm,
                         self._J_qd, out)  # fmt: skip


@register_pitch_model("model")
class ExactPitchModel(PitchModelSource):
    """The exact coupling from the Pinocchio model (the motor's reaction and the wheels'
    inertia included)."""

    needs_dynamics = True

    @classmethod
    def from_config(cls, robot, config) -> ExactPitchModel:
        return cls()

    def compute(self, terms: SagittalTerms, q0: float, ddq_arm: np.ndarray,
                out: np.ndarray) -> None:  # fmt: skip
        M, h = terms.M, terms.h
        # Sum of rows theta_w and q0: the motor torque cancels (it reacts on the body).
        _, beta = wheel_nominal_inertia(M)
        denom = M[0, 1] + M[1, 1]
        out[0] = -(h[0] + h[1]) / denom
        out[1] = beta
        out[2] = float((M[0, 2:] + M[1, 2:]) @ ddq_arm) / denom
