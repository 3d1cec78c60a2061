"""What an irregular deck costs per step against today's sinusoidal deck (issue 16).

(1) The deck command alone: ``ShipMotionDriver``'s ``deck_desired_state``
    evaluated at 10 000 successive times (what the plant pulls every step):
    Tables 4.6-4.7's sinusoids (one C++ ``Sine`` per joint) against a sea
    state of N components per joint (one C++ ``Sine`` of 5 N, two
    ``MatrixGain`` sums).
(2) The whole held-arm rig of ``benchmarks/ship_deck_cost.py`` (heavy
    payload at pose A on the PD-driven deck, h = 1 ms), sinusoids against the
    sea state: the cost per simulated step.

Usage: .venv/bin/python benchmarks/sea_state_cost.py [--components 200] [--seconds 5] [--repeats 3]
"""

import argparse
import time

from pydrake.systems.analysis import Simulator

from shipcrane_drake.diagram.ship_wiring import build_held_arm
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm
from shipcrane_drake.model.sea_state import SeaStateSpec
from shipcrane_drake.model.ship_frames import ShipMotionSpec, thesis_ship_motion
from shipcrane_drake.systems.ship_motion_driver import ShipMotionDriver

TIME_STEP = 1e-3
ARM_KP, ARM_KD = 1e8, 1e6  # benchmark fixture: holds the arm still (as ship_deck_cost.py)


def command_cost(spec, steps: int, repeats: int) -> float:
    """Best wall time per evaluation of deck_desired_state, s."""
    driver = ShipMotionDriver(spec, TIME_STEP)
    context = driver.CreateDefaultContext()
    port = driver.GetOutputPort("deck_desired_state")
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for n in range(steps):
            context.SetTime(n * TIME_STEP)
            port.Eval(context)
        best = min(best, time.perf_counter() - start)
    return best / steps


def rig_cost(spec, seconds: float, repeats: int) -> float:
    """Best wall time per simulated step of the held-arm rig, s."""
    best = float("inf")
    for _ in range(repeats):
        rig = build_held_arm(load_arm(DEFAULT_ARM), spec, "heavy", TIME_STEP, arm_kp=ARM_KP, arm_kd=ARM_KD)
        simulator = Simulator(rig.builder.Build())
        context = rig.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        rig.plant.SetPositions(context, rig.arm, rig.q)
        rig.deck.set_state(rig.plant, context, spec, 0.0)
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo(seconds)
        best = min(best, time.perf_counter() - start)
    return best / round(seconds / TIME_STEP)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--components", type=int, default=200, help="per DOF")
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3, help="best of N")
    args = parser.parse_args()
    specs = {
        "sinusoids (Tables 4.6-4.7)": thesis_ship_motion(),
        f"sea state, {args.components} components/DOF": ShipMotionSpec(
            sea_state=SeaStateSpec(components=args.components)),
    }
    print(f"h = {TIME_STEP * 1e3:g} ms, best of {args.repeats}")
    command, rig = {}, {}
    for label, spec in specs.items():
        command[label] = command_cost(spec, 10000, args.repeats)
        rig[label] = rig_cost(spec, args.seconds, args.repeats)
        print(f"{label:36s} command {command[label] * 1e6:7.2f} us/eval   "
              f"held-arm rig {rig[label] * 1e6:7.1f} us/step")
    sine, sea = specs
    print(f"sea state / sinusoids: command {command[sea] / command[sine]:.2f}x, "
          f"rig {rig[sea] / rig[sine]:.3f}x ({(rig[sea] - rig[sine]) * 1e6:+.1f} us/step)")


if __name__ == "__main__":
    main()
