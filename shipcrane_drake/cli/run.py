"""The scenario commands of the ``shipcrane`` CLI: list, validate, run.

Kept apart from ``cli/main.py`` (argument parsing) so each stays readable.
"""

import math
import sys
import time
from pathlib import Path


from shipcrane_drake.checks.config_checks import MAX_SIMULATED_S
from shipcrane_drake.cli.view import check_replay_path, finish_run_view, run_view
from shipcrane_drake.config.runaway import EXIT_INTERRUPTED, EXIT_RUNAWAY
from shipcrane_drake.model.arm import bundled_arms, load_arm
from shipcrane_drake.errors import UserInputError
from shipcrane_drake.report.outputs import remove_run_outputs
from shipcrane_drake.files import check_out_dir
from shipcrane_drake.report.run_files import write_run
from shipcrane_drake.scenarios.checks import check_scenario_source
from shipcrane_drake.scenarios.scenario import bundled_scenarios, load_scenario
from shipcrane_drake.studies.quick import planned_duration_s
from shipcrane_drake.studies.run import run_study


def list_scenarios() -> str:
    """One line per bundled scenario: name, thesis section, simulated time, description, variants.

    The simulated time is the main variant's; a variant that runs for another
    time shows its own (e.g. repeatability's shorter uncompensated run).
    """
    lines = []
    for name in bundled_scenarios():
        scenario = load_scenario(name)
        main = planned_duration_s(scenario, scenario.variants[0])
        variants = []
        for variant in scenario.variants:
            own = planned_duration_s(scenario, variant)
            variants.append(variant.name if own == main else f"{variant.name} {own:.0f} s")
        lines.append(f"{name:<22} {scenario.study:<11} {main:>4.0f} s  {scenario.description}  "
                     f"[variants: {', '.join(variants)}]")
    return "\n".join(lines)


def list_arms() -> str:
    """The bundled arms after a heading line ``arms ...``: name, joints, description (``--arm``, ``diagram.arm``)."""
    lines = ["arms (`diagram.arm: NAME|FILE`, `--arm`; docs/arms.md):"]
    for name in bundled_arms():
        arm = load_arm(name)
        joints = "".join("P" if p else "R" for p in arm.is_prismatic())
        lines.append(f"{name:<22} {joints:<11} {arm.description}")
    return "\n".join(lines)


def validate_file(name_or_path: str) -> list[str]:
    """Every problem of a scenario file (empty list: valid)."""
    return check_file(name_or_path).errors


def check_file(name_or_path: str, overrides=()):
    """InputReport (errors, warnings) of a scenario file with ``--set`` overrides."""
    return check_scenario_source(name_or_path, overrides)


def overrides_of(args) -> list[str]:
    """The ``--set`` overrides of a command, with ``--reading NAME`` as the first (``reading=NAME``)."""
    reading = getattr(args, "reading", None)
    return ([f"reading={reading}"] if reading else []) + list(args.set or [])


def print_warnings(warnings, stream=None) -> None:
    stream = stream or sys.stderr
    for warning in warnings:
        print(f"shipcrane: warning: {warning}", file=stream)


class Progress:
    """One status line: simulated time, real-time factor, ETA."""

    def __init__(self, label: str, stream=None):
        self.label = label
        self.stream = stream or sys.stderr  # at call time: a default bound at import can be closed
        self.interactive = self.stream.isatty()
        self._last = 0.0

    def __call__(self, t: float, t_end: float, wall: float) -> None:
        rate = t / wall if wall > 0 else 0.0
        eta = (t_end - t) / rate if rate > 0 else float("inf")
        line = f"{self.label}: {t:6.1f} / {t_end:.1f} s simulated, {rate:4.1f}x real time, ETA {eta:5.0f} s"
        now = time.monotonic()
        if self.interactive:
            self.stream.write("\r" + line)
            if t >= t_end:
                self.stream.write("\n")
        elif t >= t_end or now - self._last > 10:
            self.stream.write(line + "\n")
            self._last = now
        self.stream.flush()


def metrics_table(metrics: dict) -> str:
    lines = [
        f"{metrics['scenario']} [{metrics['variant']}]: payload {metrics['payload_kg']:.1f} kg, "
        f"{metrics['sim_time_s']:.1f} s simulated in {metrics['wall_time_s']:.1f} s "
        f"({metrics['realtime_factor']:.1f}x real time)",
        f"gains: {metrics['gains']['source']} (diagram.gains: {metrics['gains']['choice']}; metrics.json 'gains')",
        f"{'segment':<16}{'peak trans.':>13}{'target':>9}{'peak orient.':>14}{'target':>9}  ok",
    ]
    for seg in metrics["segments"]:
        tt = "-" if seg["target_translational_m"] is None else f"{100 * seg['target_translational_m']:.1f} cm"
        to = "-" if seg["target_orientation_deg"] is None else f"{seg['target_orientation_deg']:.1f} deg"
        ok = "-" if seg["meets_target"] is None else ("yes" if seg["meets_target"] else "NO")
        if seg.get("truncated"):
            ok = "TRUNCATED" + ("" if seg["meets_target"] is None else f" (over what ran: {ok})")
        lines.append(
            f"{seg['name']:<16}{100 * seg['peak_translational_error_m']:>10.2f} cm{tt:>9}"
            f"{seg['peak_orientation_error_deg']:>10.2f} deg{to:>9}  {ok}"
        )
    lines.append(
        f"{'all':<16}{100 * metrics['peak_translational_error_m']:>10.2f} cm  (mean "
        f"{100 * metrics['mean_translational_error_m']:.2f} cm)"
    )
    for key, label, scale, unit in (
        ("max_final_error_m", "max final error", 1000, "mm"),
        ("mean_final_error_m", "mean final error", 1000, "mm"),
        ("peak_axis_error_m", "peak error along the axis", 1000, "mm"),
        ("mean_percent_error", "mean Eq. 4.4 error", 1, "%"),
    ):
        if key in metrics:
            lines.append(f"{label}: {scale * metrics[key]:.3f} {unit}")
    loop = metrics.get("friedland_park_loop_gain")
    if loop is not None and math.isfinite(loop["peak"]):
        lines.append(f"Friedland-Park feed-through loop gain (Eq. 3.18, J {loop['inertia']}): peak {loop['peak']:.2f} "
                     f"at {loop['t_s']:.1f} s (grows above 1; gains/estimator_loop.py)")
    cut = [s for s in metrics["segments"] if s.get("truncated")]
    for seg in cut:
        lines.append(f"TRUNCATED: {seg['name']} ran {seg['start_s']:g}-{seg['end_s']:g} s of its "
                     f"{seg['start_s']:g}-{seg['scheduled_end_s']:g} s (motion and settling); judged over what ran")
    not_run = metrics.get("segments_not_run", [])
    if not_run:
        shown = ", ".join(not_run[:8]) + (f" and {len(not_run) - 8} more" if len(not_run) > 8 else "")
        lines.append(f"not run: {shown}")
    verdict = "yes" if metrics["meets_targets"] else "NO"
    if not metrics.get("complete", True) and metrics.get("stop") is None:
        verdict += f" (the run ended at {metrics['sim_time_s']:g} s, before its commands: not complete)"
    lines.append(f"meets targets: {verdict}")
    return "\n".join(lines)


def check_duration(value) -> float:
    """``--duration S``: simulated seconds, a number in (0, MAX_SIMULATED_S]."""
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        seconds = float("nan")
    if not math.isfinite(seconds) or not 0 < seconds <= MAX_SIMULATED_S:
        raise UserInputError(f"--duration {value}: must be a number of simulated seconds, > 0 and "
                             f"<= {MAX_SIMULATED_S:g} s")
    return seconds


def run_scenario_command(args) -> int:
    """``shipcrane run``: the exit code (cli/main.py RUN_EXIT_CODES): 0 ran, 1 ran but missed targets (or was
    not complete: ``--duration`` or ``--set duration_s`` ended it before its
    commands), 3 stopped by a runaway check (runaway.py), 130 interrupted
    (partial results written).

    ``--overwrite`` removes the outputs of an earlier run from ``--out``
    (metrics.json, timeseries.npz, the PNGs the tool draws, replay.html,
    run.log: :mod:`~shipcrane_drake.report.outputs`) once the inputs are
    checked, just before the run; the folder's other files are kept."""

    duration = None if getattr(args, "duration", None) is None else check_duration(args.duration)
    if duration is not None and any(item.split("=", 1)[0].strip() == "duration_s" for item in args.set or []):
        raise UserInputError("--duration and --set duration_s=...: both set the simulated time; give one")
    checked = check_file(args.scenario, overrides_of(args))
    if checked.errors:
        name = checked.scenario.name if checked.scenario is not None and checked.scenario.name else args.scenario
        raise UserInputError(
            f"scenario {name!r} is not valid ({len(checked.errors)} problem(s)):\n  - " + "\n  - ".join(checked.errors)
        )
    scenario = checked.scenario
    if duration is not None:
        scenario.duration_s = duration
    print_warnings(checked.warnings)
    variant = scenario.variant(args.variant) if args.variant else scenario.variants[0]
    config = scenario.diagram_config(variant)
    if args.no_friction_compensation:
        config.friction_compensation = False
    if args.frictionless:
        config.plant_friction = False
    if args.no_ship_compensation:
        config.ship_compensation = False
    out = Path(args.out) if args.out else Path("out") / scenario.name / variant.name
    check_out_dir(out, args.overwrite)

    live, replay = getattr(args, "meshcat", False), check_replay_path(getattr(args, "replay", None))
    view = run_view(live, replay, getattr(args, "meshcat_port", None))
    if args.overwrite:  # the inputs are checked: no output of an earlier run stays beside the new ones
        remove_run_outputs(out)
    run = run_study(scenario, variant, config=config, progress=Progress(f"{scenario.name} [{variant.name}]"),
                    visualization=view, realtime_rate=1.0 if live else 0.0)
    written = write_run(run, out)
    written += finish_run_view(view, live, replay, metrics=run.metrics)
    return finish_run(run, out, written, args.no_plots)


def finish_run(run, out: Path, written: list, no_plots: bool, extra_lines=()) -> int:
    """Draws the figures (unless ``no_plots``), prints the run's table, ``extra_lines`` and what was written;
    the exit code of ``shipcrane run`` (and ``hil run``)."""
    if not no_plots:
        # deferred: matplotlib (~0.4 s) only when figures are drawn
        from shipcrane_drake.viz.plots.run_figures import save_run_figures

        try:
            written += save_run_figures(run, out)
        except Exception as error:  # a diverged run's data may not plot; its files are written
            if run.result.completed:
                raise
            print(f"figures of the stopped run failed: {type(error).__name__}: {error}", file=sys.stderr)
    print(metrics_table(run.metrics))
    for line in extra_lines:
        print(line)
    print(f"wrote {len(written)} files to {out}/")
    print_warnings(run.run_warnings)  # a shortened run: what it cut (also in metrics.json's input_warnings)
    if not run.result.completed:
        print(f"run stopped early: {run.result.stop_reason}; what was computed was written, marked incomplete",
              file=sys.stderr)
        stop = run.result.stop
        return EXIT_INTERRUPTED if stop is None or stop.reason == "interrupted" else EXIT_RUNAWAY
    return 0 if run.metrics["meets_targets"] else 1
