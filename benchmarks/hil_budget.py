"""The controller half's compute per 1 ms period, against its budget (docs/hardware.md).

Steps the two halves of a scenario in one process, as the lockstep run does
(``hil.stepping.lockstep_in_one_process``), and times each half's step per
controller period with ``time.perf_counter``: the controller's ``step`` (its
blocks' updates, its logging and runaway checks; what a servo computer
would run) and the arm's two half-steps (the plant and the sensors; what
the arm's process runs). The one-process diagram's cost per step is timed on
the same run for comparison. No LCM: the link's own latency is the
``round trip`` of a ``shipcrane hil run``'s transport section.

Prints p50 / p99 / max per period and the margin to 1000 us. Quote ratios
measured in one run: machines differ by 5x and one machine by 2x within a day.

Usage: .venv/bin/python benchmarks/hil_budget.py [--scenario heavy-payload] [--variant compensated] [--seconds 5]
"""

import argparse
import time

import numpy as np

from shipcrane_drake.diagram.simulate import simulate
from shipcrane_drake.hil.stepping import ArmStepper, ControllerStepper
from shipcrane_drake.scenarios.scenario import load_scenario

BUDGET_US = 1000.0


def percentiles(samples_s) -> str:
    values = np.asarray(samples_s) * 1e6
    return (f"p50 {np.percentile(values, 50):6.0f} us, p99 {np.percentile(values, 99):6.0f} us, "
            f"max {values.max():7.0f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="heavy-payload")
    parser.add_argument("--variant", default="compensated")
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds (default 5)")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    config = scenario.diagram_config(scenario.variant(args.variant))

    arm = ArmStepper(config)
    controller = ControllerStepper(config, arm.hello_status())
    arm.start(controller.command())
    steps = round(args.seconds / arm.period_s)
    arm_times, controller_times = [], []
    for n in range(steps):
        tic = time.perf_counter()
        arm.advance_to_sample()
        status = arm.status()
        arm.advance_past_sample()
        toc = time.perf_counter()
        controller.step(status)
        command = controller.command()
        done = time.perf_counter()
        arm.set_command(command)
        arm_times.append(toc - tic)
        controller_times.append(done - toc)
    warm = slice(min(100, steps // 10), None)  # the first periods fill caches
    controller_times, arm_times = controller_times[warm], arm_times[warm]

    config.transport_delay_periods = 1
    start = time.perf_counter()
    simulate(config, duration_s=args.seconds)
    one_process_us = (time.perf_counter() - start) / steps * 1e6

    p99 = np.percentile(np.asarray(controller_times) * 1e6, 99)
    print(f"{args.scenario} [{args.variant}], {steps} periods of 1 ms ({args.seconds:g} s simulated)")
    print(f"  controller half per period: {percentiles(controller_times)}")
    print(f"  arm half per period:        {percentiles(arm_times)}")
    print(f"  one-process diagram per step (mean, with its set-up): {one_process_us:6.0f} us")
    print(f"  controller budget: {BUDGET_US:.0f} us per period; p99 uses {100 * p99 / BUDGET_US:.0f} % of it, "
          f"margin {BUDGET_US - p99:.0f} us")


if __name__ == "__main__":
    main()
