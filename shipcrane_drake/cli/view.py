"""The viewing commands of the ``shipcrane`` CLI: ``run --meshcat/--replay`` and ``teleop``.

Kept apart from ``cli/main.py`` (argument parsing) and ``cli/run.py`` (scenarios).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

from shipcrane_drake.checks.config_checks import validate_config
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.model.manipulator import resolve_payload
from shipcrane_drake.files import check_file_path
from shipcrane_drake.viz.arm_view import (
    ArmView,
    LIVE_PUBLISH_PERIOD_S,
    REPLAY_PUBLISH_PERIOD_S,
    replay_title,
    start_meshcat,
)
from shipcrane_drake.viz.teleop import print_result, run_teleop, teleop_config


def check_replay_path(replay: Optional[str]) -> Optional[Path]:
    """``--replay FILE.html``: refused unless it names an .html file we can write."""
    if replay is None:
        return None
    path = Path(replay)
    if path.suffix.lower() not in (".html", ".htm"):
        raise UserInputError(f"--replay {replay}: the replay is an HTML page; give a FILE.html")
    if path.is_dir():
        raise UserInputError(f"--replay {replay}: is a folder; give a FILE.html")
    return check_file_path(path, "--replay")  # not inside a file's "folder"


def run_view(live: bool, replay: Optional[Path], port: Optional[int] = None, stream=None):
    """The ArmView of ``shipcrane run`` (None without --meshcat or --replay).

    Drake's "Meshcat listening for connections at URL" only with --meshcat
    (the live view, whose URL is the point); --replay alone records quietly.
    """
    stream = stream or sys.stderr
    if not live and replay is None:
        return None

    try:
        meshcat = start_meshcat(port, announce=live)
    except RuntimeError as error:
        raise UserInputError(f"--meshcat-port {port}: Meshcat could not start: {error}") from error
    if live:
        stream.write(f"meshcat: open {meshcat.web_url()} in a browser to watch (localhost only)\n")
        stream.flush()
    period = REPLAY_PUBLISH_PERIOD_S if replay is not None else LIVE_PUBLISH_PERIOD_S
    return ArmView(meshcat, publish_period_s=period, record=replay is not None)


def finish_run_view(view, live: bool, replay: Optional[Path], stream=None, metrics: Optional[dict] = None) -> list[Path]:
    """Writes the replay (titled by the run's ``metrics``); with --meshcat on a
    terminal, keeps the viewer open until Enter."""
    stream = stream or sys.stderr
    if view is None:
        return []
    written = []
    if replay is not None:
        metrics = metrics or {}
        written.append(view.write_replay(replay, title=replay_title(metrics), duration_s=metrics.get("sim_time_s")))
        size_mb = replay.stat().st_size / 1e6
        stream.write(f"replay: wrote {replay} ({size_mb:.1f} MB, self-contained, opens offline)\n")
    if live and sys.stdin.isatty():
        stream.write(f"meshcat: the run is done; the viewer at {view.meshcat.web_url()} stays up until you press Enter\n")
        stream.flush()
        try:
            input()
        except (EOFError, KeyboardInterrupt):
            pass
    return written


def teleop_command(args) -> int:
    """``shipcrane teleop``: live operator control in real time (see teleop.py)."""

    if args.duration is not None and not args.duration > 0:
        raise UserInputError(f"--duration {args.duration}: must be > 0 (s)")
    try:
        config = teleop_config(args.payload, args.ship_motion)
        resolve_payload(config.arm_model(), args.payload)
        validate_config(config)
    except ValueError as error:  # a user error, or a plain ValueError of teleop_config
        raise UserInputError(str(error)) from error
    try:
        meshcat = start_meshcat(args.meshcat_port)
    except RuntimeError as error:
        raise UserInputError(f"--meshcat-port {args.meshcat_port}: Meshcat could not start: {error}") from error
    print(f"teleop: open {meshcat.web_url()} in a browser (localhost only); a gamepad plugged in there "
          "drives the arm, or use the sliders and keys (W/S A/D R/F J/L, Space zero, M mode, Esc stop)",
          file=sys.stderr)
    ship = "on the moving deck (Sec. 4.3.5 motion)" if args.ship_motion == "thesis" else "on a fixed base"
    until = f"for {args.duration:g} s" if args.duration else "until Stop (Esc), the gamepad's Start or Ctrl-C"
    print(f"teleop: payload {args.payload}, {ship}, real time, {until}", file=sys.stderr)
    result = run_teleop(config, meshcat, duration_s=args.duration, realtime_rate=1.0, stream=sys.stderr)
    print_result(result)
    return 0
