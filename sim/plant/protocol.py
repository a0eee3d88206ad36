"""The plant protocol: what every simulated robot offers the runners, and what one step reports.

Three backends satisfy :class:`PlantBackend`: the fast sagittal plant (:class:`~.sagittal.Plant`,
the robot that cannot turn), the exact 3D plant (:class:`~.exact.Plant3D`) and MuJoCo
(:class:`~.mujoco_plant.MujocoPlant`). Each takes the controller's one output,
:class:`~twmm_wbc.control.command.Torques`, and reads the same fields of it: ``tau_r``, ``tau_l``
and ``tau_arm``; ``tau_w`` must be their sum (the controller builds it so;
``Torques.per_wheel`` and ``Torques.sagittal`` build it for an open-loop caller). The sagittal
plant has one wheel motor: it applies ``tau_r + tau_l`` and refuses ``tau_r != tau_l``, a turn
it cannot make. Each returns one :class:`StepInfo`, whose fields mean the same on every backend.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from twmm_wbc.control.command import Torques
from twmm_wbc.errors import TwmmInputError
from twmm_wbc.validation import as_scalar

if TYPE_CHECKING:
    from .contact import WheelContact

__all__ = ["ContactEvent", "PlantBackend", "StepInfo", "read_torques", "record_contact"]


@dataclass(slots=True)  # (a step builds one: slots build faster)
class StepInfo:
    """What happened in one plant step, the same fields on every backend.

    Attributes:
        tau_r, tau_l: wheel motor torques applied [N m] (after saturation), each between the
            body and its wheel. The sagittal plant's one motor is reported as two equal
            halves of its torque.
        tau_arm: arm torques applied [N m].
        saturated: any torque clipped this step.
        saturated_wheels: (right, left) clipped; on the sagittal plant both are its motor's.
        saturated_arm: per arm joint, clipped.
        contact: the wheels' ground forces at the step's start
            (:class:`~.contact.WheelContact`). None: the backend does not compute them each
            step (the sagittal plant, whose dynamics do not need them; its
            ``contact_forces(torques)`` gives them on demand).
        at_stop: the arm joints (indices into ``q``, 0 for joint 1) at a hard stop at the end
            of the step (empty: none).
    """

    tau_r: float
    tau_l: float
    tau_arm: np.ndarray
    saturated: bool
    saturated_wheels: tuple[bool, bool]
    saturated_arm: np.ndarray
    contact: WheelContact | None = None
    at_stop: tuple[int, ...] = ()

    @property
    def tau_w(self) -> float:
        """The wheel torque of both wheels together, ``tau_r + tau_l`` [N m]."""
        return self.tau_r + self.tau_l


@dataclass
class ContactEvent:
    """The first time the contact was not ``ok``: status, time [s], wheel."""

    status: str
    t: float
    wheel: str


@runtime_checkable
class PlantBackend(Protocol):
    """A simulated robot the runners drive: the members every backend has.

    Attributes:
        robot: the plant's own model. dt: the step [s]. t: the time [s].
        contact: the last ground forces it computed (None: none yet).
        contact_event: the first contact that was not ``ok`` since :meth:`reset` (None: none).
        simulates_contact: True when the backend simulates slip and lift-off itself (MuJoCo;
            a run goes on through them), False when it only reports them (a run ends there).
        reports_contact: (optional, True when absent) False when its steps report no contact
            (the sagittal plant): the runner logs NaN ground forces.
    """

    robot: object
    t: float
    contact: WheelContact | None
    contact_event: ContactEvent | None
    simulates_contact: bool

    @property
    def dt(self) -> float:
        """The step [s]."""

    @property
    def state(self):
        """The current state (a copy)."""

    def reset(self, state=None, t: float = 0.0) -> None:
        """Put the plant in ``state`` at time ``t`` [s]."""

    def step(self, torques: Torques) -> StepInfo:
        """Advance by ``dt`` with ``torques`` held."""

    def saturate(self, torques: Torques) -> StepInfo:
        """The torques as a step would apply them (checked and clipped), without a step."""

    def contact_forces(self, torques: Torques) -> WheelContact:
        """The ground forces at the current state under ``torques`` (no step)."""

    def add_force(self, force) -> None:
        """Apply an external force on a link during its time window."""


def record_contact(plant: PlantBackend, contact: WheelContact) -> WheelContact:
    """Keep ``contact`` as the plant's last one, and the first that is not ``ok`` as its
    contact event; returns ``contact``."""
    plant.contact = contact
    if contact.status != "ok" and plant.contact_event is None:
        plant.contact_event = ContactEvent(contact.status, contact.t, contact.wheel)
    return contact


def read_torques(torques: Torques) -> tuple[float, float, np.ndarray]:
    """``(tau_r, tau_l, tau_arm)`` of the torques a plant is given.

    Args:
        torques: a :class:`~twmm_wbc.control.command.Torques`, with ``tau_w = tau_r + tau_l``.

    Returns:
        The right and left wheel torques [N m] and the arm torques [N m] (the arm's as given;
        the plant checks them).

    Raises:
        TwmmInputError: not a Torques, a wheel torque that is not a finite number, or a
            ``tau_w`` that is not ``tau_r + tau_l``; the message names the field.
    """
    if type(torques) is not Torques and not isinstance(torques, Torques):
        raise TwmmInputError(
            f"torques: expected a twmm_wbc.control.command.Torques, got {type(torques).__name__} "
            "(Torques.per_wheel(tau_r, tau_l, tau_arm) or Torques.sagittal(tau_w, tau_arm) "
            "build one; step(tau_w, tau_arm) and step(tau_r, tau_l, tau_arm) went in 0.3.0)"
        )
    tr, tl = torques.tau_r, torques.tau_l
    try:
        ok = torques.tau_w == tr + tl
    except TypeError:  # not numbers: the checks below name the field
        ok = False
    if not ok:
        _mismatch(torques)
    return tr, tl, torques.tau_arm


def _mismatch(torques: Torques) -> None:
    """Raise the error of a Torques whose ``tau_w`` is not ``tau_r + tau_l``.

    Raises:
        TwmmInputError: always, naming the first field at fault.
    """
    tr = as_scalar("tau_r", torques.tau_r)
    tl = as_scalar("tau_l", torques.tau_l)
    tw = as_scalar("tau_w", torques.tau_w)
    raise TwmmInputError(
        f"tau_w: {tw!r} N m is not tau_r + tau_l = {tr + tl!r} N m (tau_w is the sum of the "
        "wheel torques; Torques.per_wheel(tau_r, tau_l, tau_arm) fills it)"
    )
