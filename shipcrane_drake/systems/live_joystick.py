"""LiveJoystickSource: the operator's rate commands read live (teleoperation).

The live sibling of ``JoystickRateSource`` (Sec. 2.3.1: the operator commands
a velocity through the joystick; resolved-rate control turns it into joint
motion), with the same output ports, so ``build_diagram(config,
command_source=LiveJoystickSource(...))`` drops it in its place.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import numpy as np
from pydrake.systems.framework import LeafSystem

from shipcrane_drake.config.commands import MODE_CARTESIAN, MODE_JOINT


@dataclasses.dataclass
class OperatorCommand:
    """What the operator asks for at one instant.

    cartesian: [angular rad/s (3); translational m/s (3)], base coordinates.
    joint: joint rates, rad/s (m/s for joint 3).
    mode: MODE_CARTESIAN (0) or MODE_JOINT (1).
    """

    cartesian: np.ndarray
    joint: np.ndarray
    mode: float = MODE_CARTESIAN


class LiveJoystickSource(LeafSystem):
    """The operator's joystick, read live (Sec. 2.3.1), for teleoperation.

    Every ``poll_period_s`` (a discrete update, so the read is cheap and
    deterministic in simulated time) it calls ``read_command(t)`` (an
    :class:`OperatorCommand`) and moves its outputs toward it through a
    first-order filter of time constant ``smoothing_s``: a joystick whose
    stick is let go returns smoothly, as the thesis assumes of operator
    commands (Sec. 4.2, assumption 3). A mode change takes effect at once and
    restarts from rest (the other mode's rates are dropped), so a switch never
    carries a velocity over.

    Output ports (discrete state; the ports of ``JoystickRateSource``):
        cartesian_velocity (6): [angular rad/s; translational m/s], base coordinates.
        joint_velocity (6): rad/s (m/s, joint 3).
        mode (1): 0 = Cartesian (resolved-rate), 1 = direct joint control.
        segment_index (1): the number of mode switches so far (a live run is
            one open-ended segment per mode period).
    """

    def __init__(self, read_command: Callable[[float], OperatorCommand], poll_period_s: float = 0.02,
                 smoothing_s: float = 0.15):
        super().__init__()
        if not math.isfinite(poll_period_s) or poll_period_s <= 0:
            raise ValueError(f"LiveJoystickSource: poll_period_s = {poll_period_s} must be > 0 (s)")
        if not math.isfinite(smoothing_s) or smoothing_s < 0:
            raise ValueError(f"LiveJoystickSource: smoothing_s = {smoothing_s} must be >= 0 (s)")
        self._read = read_command
        self.poll_period_s = float(poll_period_s)
        self._alpha = 1.0 if smoothing_s == 0 else 1.0 - math.exp(-poll_period_s / smoothing_s)
        self._cart = self.DeclareDiscreteState(6)
        self._joint = self.DeclareDiscreteState(6)
        self._mode = self.DeclareDiscreteState(1)
        self._index = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(self.poll_period_s, 0.0, self._update)
        self.DeclareStateOutputPort("cartesian_velocity", self._cart)
        self.DeclareStateOutputPort("joint_velocity", self._joint)
        self.DeclareStateOutputPort("mode", self._mode)
        self.DeclareStateOutputPort("segment_index", self._index)

    def _update(self, context, discrete_state) -> None:
        command = self._read(context.get_time())
        mode = MODE_JOINT if command.mode == MODE_JOINT else MODE_CARTESIAN
        old_mode = context.get_discrete_state(self._mode).GetAtIndex(0)
        cart = context.get_discrete_state(self._cart).value()
        joint = context.get_discrete_state(self._joint).value()
        if mode != old_mode:
            cart, joint = np.zeros(6), np.zeros(6)
            index = context.get_discrete_state(self._index).GetAtIndex(0) + 1.0
            discrete_state.get_mutable_vector(self._index).SetAtIndex(0, index)
        target_cart = np.asarray(command.cartesian, float) if mode == MODE_CARTESIAN else np.zeros(6)
        target_joint = np.asarray(command.joint, float) if mode == MODE_JOINT else np.zeros(6)
        discrete_state.get_mutable_vector(self._cart).set_value(cart + self._alpha * (target_cart - cart))
        discrete_state.get_mutable_vector(self._joint).set_value(joint + self._alpha * (target_joint - joint))
        discrete_state.get_mutable_vector(self._mode).SetAtIndex(0, mode)
