"""The blocks of the thesis's control diagram, one Drake system each (Figs. 2.3-3.9).

Each module holds one block (or a few small ones of one job); the block
classes are importable from here. ``_arguments.py`` (the argument checks) and
``_discrete.py`` (what the digital joint controllers share) are private.
"""

from shipcrane_drake.systems.contact_mode import ContactModeSchedule, FittedFrictionFeedforward
from shipcrane_drake.systems.friedland_park import FriedlandParkEstimator
from shipcrane_drake.systems.gravity_ship_compensator import FixedPoseHolding, GravityShipCompensator
from shipcrane_drake.systems.joint_friction_plant import JointFrictionPlant
from shipcrane_drake.systems.joint_pid import JointPidController
from shipcrane_drake.systems.joystick import JoystickRateSource
from shipcrane_drake.systems.live_joystick import LiveJoystickSource, OperatorCommand
from shipcrane_drake.systems.resolved_rate_ik import ResolvedRateIK
from shipcrane_drake.systems.runaway_monitor import RunawayMonitor, RunStop
from shipcrane_drake.systems.sensor_faults import (
    BaseSensorFaultBlock,
    EncoderFaultBlock,
    LoadCellFallback,
    LoadCellFaultBlock,
)
from shipcrane_drake.systems.ship_motion_driver import BaseAccelerometers, FixedBase, ShipMotionDriver
from shipcrane_drake.systems.torque_controller import TorqueController
from shipcrane_drake.systems.wind_disturbance import WindDisturbance

__all__ = [
    "BaseAccelerometers",
    "BaseSensorFaultBlock",
    "ContactModeSchedule",
    "EncoderFaultBlock",
    "FittedFrictionFeedforward",
    "FixedBase",
    "FixedPoseHolding",
    "FriedlandParkEstimator",
    "GravityShipCompensator",
    "JointFrictionPlant",
    "JointPidController",
    "JoystickRateSource",
    "LiveJoystickSource",
    "LoadCellFallback",
    "LoadCellFaultBlock",
    "OperatorCommand",
    "ResolvedRateIK",
    "RunStop",
    "RunawayMonitor",
    "ShipMotionDriver",
    "TorqueController",
    "WindDisturbance",
]
