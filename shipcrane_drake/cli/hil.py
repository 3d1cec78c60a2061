"""``shipcrane hil``: the controller and the arm as two processes over LCM (docs/hardware.md).

``hil controller`` and ``hil arm`` are the two long-running halves;
``hil run`` starts both on this host and writes what ``shipcrane run``
writes, plus a ``transport`` section in metrics.json.
"""

import argparse
import sys
from pathlib import Path

from shipcrane_drake.cli.arguments import add_command, add_overwrite_argument, exit_codes
from shipcrane_drake.cli.run import Progress, check_duration, check_file, finish_run, overrides_of, print_warnings
from shipcrane_drake.config.runaway import EXIT_INTERRUPTED, EXIT_RUNAWAY
from shipcrane_drake.errors import ConfigError, UserInputError
from shipcrane_drake.files import check_out_dir
from shipcrane_drake.report.outputs import remove_run_outputs
from shipcrane_drake.report.run_files import write_run

CLOCK_HELP = ("lockstep (default): the arm waits for the answer to each status, deterministic (the logs of "
              "`diagram.transport_delay_periods: 1`); realtime: both paced by the wall clock at 1.0, the "
              "newest message used")


def _scenario_arguments(parser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO|FILE", help="a bundled scenario name or a .yaml file")
    parser.add_argument("--variant", help="which variant of the scenario (default: the first)")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario field")
    parser.add_argument("--duration", metavar="S", help="simulated seconds (default: the end of the commands)")
    parser.add_argument("--clock", choices=("lockstep", "realtime"), default="lockstep", help=CLOCK_HELP)
    parser.add_argument("--lcm", metavar="URL", default=None,
                        help="the LCM URL (default udpm://239.255.76.67:7667?ttl=0: this host only)")
    parser.add_argument("--handshake-timeout", metavar="S", type=float, default=None,
                        help="wait this long for the other half's first message (default 20 s)")
    parser.add_argument("--command-timeout", metavar="S", type=float, default=None,
                        help="arm: brake after this long without a new command (default: lockstep 10 s, "
                             "realtime 0.5 s)")
    parser.add_argument("--status-timeout", metavar="S", type=float, default=None,
                        help="controller: command HOLD after this long without a new status (default: lockstep "
                             "10 s, realtime 0.5 s)")
    parser.add_argument("--allow-network", action="store_true",
                        help="allow a URL whose ttl > 0 sends the arm's commands beyond this host (LCM has no "
                             "authentication: only on an isolated network)")


def _half_arguments(parser) -> None:
    _scenario_arguments(parser)
    parser.add_argument("--record", metavar="DIR", default=None,
                        help="where the half writes its record (default: out/hil/SCENARIO)")
    parser.add_argument("--channel-prefix", default="", help="prefix of the two channels' names (tests, parallel runs)")
    parser.add_argument("--no-warnings", action="store_true", help=argparse.SUPPRESS)  # `hil run` printed them


HALF_CODES = exit_codes((0, "the half ran to the end of the run; its record is written"),
                        (2, "bad input: the message names the option or scenario field and what it allows"),
                        (3, "stopped: its runaway monitor, a watchdog (no status, no command) or the other half's "
                            "BRAKE/HOLD; the record says which"),
                        (130, "interrupted (Ctrl-C, SIGTERM): the record of what ran is written"))


def add_hil_command(commands) -> None:
    hil = add_command(commands, "hil", "the controller and the arm as two processes over LCM",
                      exit_codes((0, "see each subcommand's --help")))
    sub = hil.add_subparsers(dest="hil_command", metavar="SUBCOMMAND", required=True)
    controller = add_command(sub, "controller", "the servo computer's half: joystick, IK, PID, torque loops, "
                                                "estimators, feed-forward, runaway monitor", HALF_CODES)
    _half_arguments(controller)
    controller.set_defaults(func=lambda args: half_command(args, "controller"))
    arm = add_command(sub, "arm", "the arm's half: plant, friction, deck, sensors and their faults", HALF_CODES)
    _half_arguments(arm)
    arm.set_defaults(func=lambda args: half_command(args, "arm"))
    run = add_command(sub, "run", "both halves on this host: metrics.json, timeseries.npz, figures, transport",
                      exit_codes((0, "the run completed and met every judged target"),
                                 (1, "a judged target was missed, or the run was not complete"),
                                 (2, "bad input: the message names the option or field"),
                                 (3, "stopped (runaway monitor, watchdog): what ran is written, marked incomplete"),
                                 (130, "interrupted: what ran is written, marked incomplete")))
    _scenario_arguments(run)
    run.add_argument("--out", metavar="DIR", help="output folder (default: out/hil/SCENARIO/VARIANT)")
    add_overwrite_argument(run)
    run.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    run.set_defaults(func=run_command)


def _checked(args):
    """(scenario, variant, config, url) of the arguments, or UserInputError naming what is wrong."""
    from shipcrane_drake.hil.half_diagram import hil_problems  # deferred: pydrake and lcm load only when run
    from shipcrane_drake.hil.link import DEFAULT_URL, url_problems  # deferred: pydrake and lcm load only when run

    url = args.lcm or DEFAULT_URL
    problems = url_problems(url, args.allow_network)
    checked = check_file(args.scenario, overrides_of(args))
    if checked.errors:
        raise UserInputError(f"scenario {args.scenario!r} is not valid ({len(checked.errors)} problem(s)):\n  - "
                             + "\n  - ".join(checked.errors))
    scenario = checked.scenario
    if args.duration is not None:
        scenario.duration_s = check_duration(args.duration)
    if not getattr(args, "no_warnings", False):
        print_warnings(checked.warnings)
    try:
        variant = scenario.variant(args.variant) if args.variant else scenario.variants[0]
    except (KeyError, ValueError) as error:
        raise UserInputError(f"--variant {args.variant}: {error}") from None
    config = scenario.diagram_config(variant)
    problems += hil_problems(config)
    if config.transport_delay_periods:
        problems.append(f"diagram.transport_delay_periods: {config.transport_delay_periods} must be 0 for a run "
                        "over LCM (the link itself is the delay; lockstep equals 1)")
    if problems:
        raise UserInputError("cannot run over LCM:\n  - " + "\n  - ".join(problems))
    return scenario, variant, config, url


TIMEOUT_OPTIONS = (("handshake_timeout", "handshake_timeout_s"), ("command_timeout", "command_timeout_s"),
                   ("status_timeout", "status_timeout_s"))


def _timing(args):
    """The LinkTiming of ``--clock`` with the timeouts given; UserInputError for one out of (0, 3600] s."""
    import math  # deferred: pydrake and lcm load only when run

    from shipcrane_drake.hil.processes import default_timing  # deferred: pydrake and lcm load only when run

    timing = default_timing(args.clock)
    for option, field in TIMEOUT_OPTIONS:
        value = getattr(args, option)
        if value is None:
            continue
        if not math.isfinite(value) or not 0 < value <= 3600:
            raise UserInputError(f"--{option.replace('_', '-')} {value:g}: must be a number of seconds in (0, 3600]")
        setattr(timing, field, value)
    return timing


def _timeout_arguments(args) -> list[str]:
    return [f"--{option.replace('_', '-')}={getattr(args, option)!r}" for option, _ in TIMEOUT_OPTIONS
            if getattr(args, option) is not None]


def _end_time(scenario, config) -> float:
    from shipcrane_drake.diagram.simulate import end_time  # deferred: pydrake and lcm load only when run

    return end_time(config, scenario.duration_s)


def half_command(args, side: str) -> int:
    import lcm  # deferred: pydrake and lcm load only when run

    from shipcrane_drake.hil.processes import run_arm, run_controller  # deferred: pydrake and lcm load only when run

    scenario, variant, config, url = _checked(args)
    timing = _timing(args)
    record = Path(args.record) if args.record else Path("out") / "hil" / scenario.name
    lcm_object = lcm.LCM(url)
    t_end = _end_time(scenario, config)
    try:
        if side == "arm":
            result = run_arm(config, t_end, lcm_object, args.clock, timing, channel_prefix=args.channel_prefix,
                             record_folder=record, progress=Progress(f"hil arm {scenario.name} [{variant.name}]"))
        else:
            result = run_controller(config, t_end, lcm_object, args.clock, timing, channel_prefix=args.channel_prefix,
                                    record_folder=record)
    except ConfigError as error:
        raise UserInputError(str(error)) from None
    if result.stop is not None:
        print(f"hil {side}: {result.stop['message']}", file=sys.stderr)
        return EXIT_INTERRUPTED if result.stop["reason"] == "interrupted" else EXIT_RUNAWAY
    return 0


def transport_lines(transport: dict) -> list[str]:
    arm, controller = transport["arm"], transport["controller"]
    received, status = arm["commands_received"], controller["status_received"]
    lines = [f"transport ({transport['clock']}, {transport['url']}):",
             f"  status: {arm['status_sent']} sent ({arm['status_resent']} resent), {status['received']} received, "
             f"{status['lost']} lost, {status['duplicate'] + status['repeat']} duplicated, {status['late']} late, "
             f"{status['malformed']} malformed, {status['foreign']} foreign",
             f"  commands: {controller['commands_sent']} sent, {received['received']} received, {received['lost']} "
             f"lost, {received['duplicate'] + received['repeat']} duplicated, {received['late']} late, "
             f"{received['malformed']} malformed, {received['foreign']} foreign (dropped)",
             f"  arm: {arm['stale_periods']} periods without a new command, {arm['missed_deadlines']} missed 1 ms "
             "deadlines" + ("" if arm.get("lag_s") is None else f", {arm['lag_s']:.3f} s behind the wall clock at "
                                                                 "the end")]
    trip = arm["round_trip"]
    if trip.get("count"):
        lines.append(f"  round trip status -> command: p50 {trip['p50_us']:.0f} us, p99 {trip['p99_us']:.0f} us, "
                     f"max {trip['max_us']:.0f} us ({trip['count']} answers)")
    compute = controller["compute_per_period"]
    if compute.get("count"):
        lines.append(f"  controller compute per period: p50 {compute['p50_us']:.0f} us, p99 {compute['p99_us']:.0f} "
                     f"us, max {compute['max_us']:.0f} us of a 1000 us period")
    return lines


def run_command(args) -> int:
    from shipcrane_drake.hil.two_process import TwoProcessSimulator  # deferred: pydrake and lcm load only when run
    from shipcrane_drake.studies.run import run_study  # deferred: pydrake and lcm load only when run

    scenario, variant, config, url = _checked(args)
    _timing(args)  # checked here; the halves get the options
    out = Path(args.out) if args.out else Path("out") / "hil" / scenario.name / variant.name
    check_out_dir(out, args.overwrite)
    if args.overwrite:
        remove_run_outputs(out)
    child = [args.scenario, "--variant", variant.name, "--no-warnings"] + [f"--set={item}" for item in overrides_of(args)]
    if args.allow_network:
        child.append("--allow-network")
    child += _timeout_arguments(args)
    simulator = TwoProcessSimulator(child, out, args.clock, url, _end_time(scenario, config))
    run = run_study(scenario, variant, config=config, simulator=simulator)
    run.metrics["transport"] = simulator.transport
    return finish_run(run, out, write_run(run, out), args.no_plots, transport_lines(simulator.transport))
