"""``shipcrane teleop``: drive the arm live, in real time, from a browser.

The operator of the thesis drives the payload with a joystick through
resolved-rate control (Sec. 2.3.1); here the joystick is a gamepad plugged
into the browser showing Meshcat (Meshcat's gamepad support, the W3C standard
mapping), with Meshcat sliders and keys as a fall-back. ``run_teleop`` builds
the full control diagram with a :class:`~.systems.live_joystick.LiveJoystickSource`
reading a :class:`TeleopPanel` in place of the scripted ``JoystickRateSource``,
and advances the Simulator at a target real-time rate of 1.0.

Controls (the panel's labels say the same):

* gamepad, Cartesian mode: left stick up/down -> x (away from / toward the
  base), left/right -> y; right stick up/down -> z, left/right -> yaw (about
  z); bumpers LB/RB -> roll (about x) -/+; triggers LT/RT -> pitch (about y) -/+.
* gamepad, joint mode: left stick x -> joint 1, left stick y (up) -> joint 2,
  right stick y (up) -> joint 3, right stick x -> joint 4, LB/RB -> joint 5
  -/+, LT/RT -> joint 6 -/+.
* gamepad buttons: A switches the mode, Start stops the run.
* sliders: one per Cartesian rate and one per joint rate (the active mode's
  six are read); keys W/S, A/D, R/F (x, y, z) and J/L (yaw) step the Cartesian
  sliders; Space (button "Zero rates") zeroes every slider; M (button
  "Switch mode") switches the mode; Escape (button "Stop") stops.
* gamepad and sliders add.

The IK's singularity refusal (Sec. 2.3.3: a Cartesian step whose Jacobian's
condition number would exceed the limit is refused) shows as a panel entry
"SINGULARITY: step refused (switch to joint mode)" and a red sphere at the
tool; a joint-limit stop shows as "JOINT LIMIT reached".
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from typing import Callable, Optional

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import LeafSystem

from shipcrane_drake.config.commands import MODE_CARTESIAN, MODE_JOINT
from shipcrane_drake.config.diagram_config import DiagramConfig
from shipcrane_drake.diagram.builder import DiagramHandles, build_diagram
from shipcrane_drake.model.ship_frames import thesis_ship_motion
from shipcrane_drake.systems.live_joystick import LiveJoystickSource, OperatorCommand
from shipcrane_drake.viz.arm_view import ArmView

# The panel's full-scale rates: about the peak speeds of the Chapter 4 studies
# (0.1 m/s; docs/model.md). The thesis gives no joystick scaling.
MAX_TRANSLATION_M_S = 0.1
MAX_ROTATION_RAD_S = 0.1
MAX_JOINT_RAD_S = 0.1
MAX_PRISMATIC_M_S = 0.05
STICK_DEADZONE = 0.1
POLL_PERIOD_S = 0.02  # 50 Hz, a joystick's usual update rate
STATUS_PERIOD_S = 0.1
ADVANCE_CHUNK_S = 0.05  # how often the loop looks at the stop controls

# (label, index into [w; v], decrement key, increment key)
CARTESIAN_SLIDERS = (
    ("x rate (m/s)", 3, "KeyS", "KeyW"),
    ("y rate (m/s)", 4, "KeyD", "KeyA"),
    ("z rate (m/s)", 5, "KeyF", "KeyR"),
    ("roll rate (rad/s)", 0, "", ""),
    ("pitch rate (rad/s)", 1, "", ""),
    ("yaw rate (rad/s)", 2, "KeyL", "KeyJ"),
)
JOINT_SLIDERS = tuple(
    (f"joint {i + 1} rate ({'m/s' if i == 2 else 'rad/s'})", i) for i in range(6)
)
MODE_BUTTON = "Switch mode (M)"
ZERO_BUTTON = "Zero rates (Space)"
STOP_BUTTON = "Stop (Esc)"
REFUSAL_LABEL = "SINGULARITY: step refused (switch to joint mode)"
LIMIT_LABEL = "JOINT LIMIT reached"
MODE_NAMES = {MODE_CARTESIAN: "Cartesian", MODE_JOINT: "joint"}

# W3C standard gamepad mapping.
AXIS_LEFT_X, AXIS_LEFT_Y, AXIS_RIGHT_X, AXIS_RIGHT_Y = 0, 1, 2, 3
BUTTON_A, BUTTON_LB, BUTTON_RB, BUTTON_LT, BUTTON_RT, BUTTON_START = 0, 4, 5, 6, 7, 9


def _deadzone(value: float) -> float:
    if abs(value) < STICK_DEADZONE:
        return 0.0
    return math.copysign((abs(value) - STICK_DEADZONE) / (1.0 - STICK_DEADZONE), value)


def gamepad_rates(axes, buttons) -> tuple[np.ndarray, np.ndarray]:
    """(cartesian [w; v], joint) rates, each in [-1, 1] full scale, of a standard gamepad."""
    axes = list(axes) + [0.0] * (4 - len(axes))
    buttons = list(buttons) + [0.0] * (10 - len(buttons))
    lx, ly, rx, ry = (_deadzone(float(axes[i])) for i in (AXIS_LEFT_X, AXIS_LEFT_Y, AXIS_RIGHT_X, AXIS_RIGHT_Y))
    bumper = float(buttons[BUTTON_RB]) - float(buttons[BUTTON_LB])
    trigger = float(buttons[BUTTON_RT]) - float(buttons[BUTTON_LT])
    # Stick "up" reads negative on the standard mapping.
    cartesian = np.array([bumper, trigger, -rx, -ly, -lx, -ry])
    joint = np.array([lx, -ly, -ry, rx, bumper, trigger])
    return cartesian, joint


class TeleopPanel:
    """The operator's controls in Meshcat: gamepad, sliders, keys, buttons.

    ``read_gamepad(t)`` (default: ``meshcat.GetGamepad()``) returns an object
    with ``index`` (None: no gamepad), ``axes`` and ``button_values``; tests
    pass a scripted one (t: simulated time, s). ``command(t)`` is the :class:`LiveJoystickSource` reader.
    """

    def __init__(self, meshcat, read_gamepad: Optional[Callable[[float], object]] = None):
        self.meshcat = meshcat
        self._read_gamepad = read_gamepad or (lambda t: meshcat.GetGamepad())
        for label, _, down, up in CARTESIAN_SLIDERS:
            top = MAX_TRANSLATION_M_S if "m/s" in label else MAX_ROTATION_RAD_S
            meshcat.AddSlider(label, -top, top, top / 20, 0.0, decrement_keycode=down, increment_keycode=up)
        for label, i in JOINT_SLIDERS:
            top = MAX_PRISMATIC_M_S if i == 2 else MAX_JOINT_RAD_S
            meshcat.AddSlider(label, -top, top, top / 20, 0.0)
        meshcat.AddButton(MODE_BUTTON, "KeyM")
        meshcat.AddButton(ZERO_BUTTON, "Space")
        meshcat.AddButton(STOP_BUTTON, "Escape")
        self.mode = MODE_CARTESIAN
        self._mode_clicks = 0
        self._zero_clicks = 0
        self._gamepad_a = False
        self._gamepad_stop = False
        self._shown = {}
        self._mode_label = None
        self._show_mode()

    # The operator's side -------------------------------------------------
    def command(self, t: float) -> OperatorCommand:
        clicks = self.meshcat.GetButtonClicks(ZERO_BUTTON)
        if clicks != self._zero_clicks:
            self._zero_clicks = clicks
            for label, *_ in CARTESIAN_SLIDERS + JOINT_SLIDERS:
                self.meshcat.SetSliderValue(label, 0.0)
        cartesian = np.zeros(6)
        for label, index, *_ in CARTESIAN_SLIDERS:
            cartesian[index] = self.meshcat.GetSliderValue(label)
        joint = np.array([self.meshcat.GetSliderValue(label) for label, _ in JOINT_SLIDERS])
        toggle = False
        clicks = self.meshcat.GetButtonClicks(MODE_BUTTON)
        if clicks != self._mode_clicks:
            toggle = (clicks - self._mode_clicks) % 2 == 1
            self._mode_clicks = clicks
        pad = self._read_gamepad(t)
        if pad is not None and pad.index is not None:
            buttons = list(pad.button_values)
            cart_scale, joint_scale = gamepad_rates(pad.axes, buttons)
            cartesian += cart_scale * np.array([MAX_ROTATION_RAD_S] * 3 + [MAX_TRANSLATION_M_S] * 3)
            joint += joint_scale * np.array([MAX_JOINT_RAD_S] * 2 + [MAX_PRISMATIC_M_S] + [MAX_JOINT_RAD_S] * 3)
            a_pressed = len(buttons) > BUTTON_A and buttons[BUTTON_A] > 0.5
            toggle ^= a_pressed and not self._gamepad_a  # on the press, not while held
            self._gamepad_a = a_pressed
            self._gamepad_stop |= len(buttons) > BUTTON_START and buttons[BUTTON_START] > 0.5
        if toggle:
            self.mode = MODE_JOINT if self.mode == MODE_CARTESIAN else MODE_CARTESIAN
            self._show_mode()
        return OperatorCommand(cartesian=cartesian, joint=joint, mode=self.mode)

    def stop_requested(self) -> bool:
        return self._gamepad_stop or self.meshcat.GetButtonClicks(STOP_BUTTON) > 0

    # The operator's display ---------------------------------------------
    def _show(self, label: str, on: bool) -> None:
        """A panel entry as a status line (a button whose label is the message)."""
        if self._shown.get(label, False) == on:
            return
        self._shown[label] = on
        if on:
            self.meshcat.AddButton(label)
        else:
            self.meshcat.DeleteButton(label)

    def _show_mode(self) -> None:
        label = f"mode: {MODE_NAMES[self.mode]}"
        if self._mode_label is not None:
            self._show(self._mode_label, False)
        self._mode_label = label
        self._show(label, True)

    def show_ik_status(self, refused: bool, joint_limit: bool) -> None:
        self._show(REFUSAL_LABEL, refused)
        self._show(LIMIT_LABEL, joint_limit)


class IkStatusMonitor(LeafSystem):
    """Shows the resolved-rate IK's refusals to the operator (Sec. 2.3.3).

    A viewer, not a block of the thesis: every ``period_s`` (periodic publish)
    it passes ``ResolvedRateIK.status`` to ``panel.show_ik_status`` and counts
    the samples with a singularity refusal or a joint limit.

    Input ports:
        ik_status (2): [singularity refused, joint limit reached] (0/1).
    """

    def __init__(self, panel: TeleopPanel, period_s: float = STATUS_PERIOD_S):
        super().__init__()
        self._panel = panel
        self._status = self.DeclareVectorInputPort("ik_status", 2)
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)
        self.refused_samples = 0
        self.limit_samples = 0

    def _publish(self, context) -> None:
        refused, limit = (bool(v > 0.5) for v in self._status.Eval(context))
        self.refused_samples += refused
        self.limit_samples += limit
        self._panel.show_ik_status(refused, limit)


class TeleopView(ArmView):
    """ArmView plus the operator's status display (IkStatusMonitor)."""

    def __init__(self, meshcat, panel: TeleopPanel, **kwargs):
        super().__init__(meshcat, **kwargs)
        self.panel = panel
        self.monitor: Optional[IkStatusMonitor] = None

    def add_to_builder(self, builder, plant, scene_graph, arm, controller_model, systems, ship=False):
        added = super().add_to_builder(builder, plant, scene_graph, arm, controller_model, systems, ship=ship)
        monitor = IkStatusMonitor(self.panel)
        monitor.set_name("IkStatusMonitor")
        self.monitor = builder.AddSystem(monitor)
        builder.Connect(systems["ResolvedRateIK"].GetOutputPort("status"), monitor.GetInputPort("ik_status"))
        added["ik_status_monitor"] = self.monitor
        return added


@dataclasses.dataclass
class TeleopResult:
    handles: DiagramHandles
    sim_time_s: float
    wall_time_s: float
    stop_reason: str
    start_position_m: np.ndarray  # end-effector, base coordinates
    end_position_m: np.ndarray
    start_q: np.ndarray
    end_q: np.ndarray
    refused_samples: int
    limit_samples: int
    signals: dict

    @property
    def realtime_rate(self) -> float:
        """Simulated seconds per wall second over the run (1.0 = kept real time)."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else float("inf")


def run_teleop(
    config: DiagramConfig,
    meshcat,
    duration_s: Optional[float] = None,
    realtime_rate: float = 1.0,
    read_gamepad: Optional[Callable[[float], object]] = None,
    on_start: Optional[Callable[[TeleopPanel], None]] = None,
    stream=None,
) -> TeleopResult:
    """Runs the arm under live operator control until stopped or ``duration_s``.

    Args:
        config: the diagram (payload, ship motion, ...); its ``commands`` are ignored.
        meshcat: the server (``visualization.start_meshcat``).
        duration_s: simulated seconds to run (None: until Stop, Escape, the
            gamepad's Start or Ctrl-C).
        realtime_rate: the Simulator's target real-time rate (1.0 for teleoperation).
        read_gamepad: ``read_gamepad(t)`` replaces ``meshcat.GetGamepad()`` (scripted input, tests).
        on_start: called with the panel once it exists (scripted sliders).
        stream: where a one-line real-time-rate status goes every few seconds (None: nowhere).
    """
    if duration_s is not None and (not math.isfinite(duration_s) or duration_s <= 0):
        raise ValueError(f"duration_s: {duration_s} must be > 0 (s)")
    meshcat.DeleteAddedControls()
    panel = TeleopPanel(meshcat, read_gamepad=read_gamepad)
    if on_start is not None:
        on_start(panel)
    source = LiveJoystickSource(panel.command, poll_period_s=POLL_PERIOD_S)
    view = TeleopView(meshcat, panel)
    diagram, handles = build_diagram(config, visualization=view, command_source=source)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    handles.initialize(diagram, context)
    simulator.set_target_realtime_rate(realtime_rate)
    simulator.Initialize()
    simulator.ResetStatistics()
    model = handles.controller_model
    q_start = handles.q0.copy()
    reason = "duration reached"
    start = time.perf_counter()
    last_status = start
    try:
        while True:
            t = context.get_time()
            if duration_s is not None and t >= duration_s - 1e-9:
                break
            if panel.stop_requested():
                reason = "stopped by the operator"
                break
            target = t + ADVANCE_CHUNK_S
            simulator.AdvanceTo(target if duration_s is None else min(target, duration_s))
            now = time.perf_counter()
            if stream is not None and now - last_status > 5.0:
                last_status = now
                stream.write(f"teleop: {context.get_time():7.1f} s simulated, "
                             f"{context.get_time() / (now - start):.2f}x real time, mode "
                             f"{MODE_NAMES[panel.mode]}\n")
                stream.flush()
    except KeyboardInterrupt:
        reason = "interrupted (Ctrl-C)"
    wall = time.perf_counter() - start
    plant_context = handles.plant.GetMyContextFromRoot(context)
    q_end = handles.plant.GetPositions(plant_context, handles.arm)
    return TeleopResult(
        handles=handles,
        sim_time_s=context.get_time(),
        wall_time_s=wall,
        stop_reason=reason,
        start_position_m=model.end_effector_pose(q_start).translation(),
        end_position_m=model.end_effector_pose(q_end).translation(),
        start_q=q_start,
        end_q=q_end,
        refused_samples=view.monitor.refused_samples,
        limit_samples=view.monitor.limit_samples,
        signals=handles.logs(context),
    )


def teleop_config(payload: str = "heavy", ship_motion: str = "none") -> DiagramConfig:
    """The diagram of a teleoperation session: pose A, auto gains, no scripted commands."""
    if ship_motion not in ("none", "thesis"):
        raise ValueError(f"--ship-motion {ship_motion!r}: must be 'none' (fixed base) or 'thesis' (Sec. 4.3.5)")
    config = DiagramConfig(payload=payload, commands=[])
    config.ship_motion = thesis_ship_motion() if ship_motion == "thesis" else None
    return config


def print_result(result: TeleopResult, stream=None) -> None:
    stream = stream or sys.stdout
    moved = result.end_position_m - result.start_position_m
    stream.write(
        f"teleop: {result.stop_reason}; {result.sim_time_s:.1f} s simulated in {result.wall_time_s:.1f} s "
        f"wall: held {result.realtime_rate:.3f}x real time (target 1.0)\n"
        f"end-effector moved [{moved[0]:+.3f}, {moved[1]:+.3f}, {moved[2]:+.3f}] m (base coordinates); "
        f"singularity refusals in {result.refused_samples} status samples, joint limits in {result.limit_samples}\n"
    )
