"""What the moving deck costs: real-time factor of 10 s at a 1 ms step.

(a) the arm with the heavy payload, base welded to the world;
(b) the same arm welded to the PD-driven deck of ``shipcrane_drake.model.ship_deck``,
    driven by ``thesis_ship_motion()`` (Tables 4.6-4.7).

Both hold pose A the same way (``diagram.ship_wiring.build_held_arm``, the
rig of tests/test_ship_motion.py): stiff PD-controlled arm actuators (SAP, so
(a) uses SAP too) plus the Eq. 3.4 holding torque computed from the base's
field (upright gravity in (a), ``ShipMotionDriver``'s ``gravity_in_base`` in
(b)), so the difference is the deck's five joints, their implicit PD terms
and the driver.

Usage: .venv/bin/python benchmarks/ship_deck_cost.py [--seconds 10] [--repeats 3]
"""

import argparse
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from shipcrane_drake.diagram.ship_wiring import build_held_arm
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm
from shipcrane_drake.model.ship_frames import thesis_ship_motion

TIME_STEP = 1e-3
PAYLOAD = "heavy"
ARM_KP, ARM_KD = 1e8, 1e6  # benchmark fixture: holds the arm still


def build(moving: bool):
    spec = thesis_ship_motion()
    rig = build_held_arm(load_arm(DEFAULT_ARM), spec if moving else None, PAYLOAD, TIME_STEP, arm_kp=ARM_KP, arm_kd=ARM_KD)
    plant, deck, arm, q_A = rig.plant, rig.deck, rig.arm, rig.q
    simulator = Simulator(rig.builder.Build())
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, arm, q_A)
    if moving:
        deck.set_state(plant, plant_context, spec, 0.0)
    simulator.Initialize()
    return simulator, plant, plant_context, arm, q_A


def run(moving: bool, seconds: float, repeats: int):
    best = float("inf")
    for _ in range(repeats):
        simulator, plant, plant_context, arm, q_A = build(moving)
        start = time.perf_counter()
        simulator.AdvanceTo(seconds)
        best = min(best, time.perf_counter() - start)
    drift = np.abs(plant.GetPositions(plant_context, arm) - q_A).max()
    return best, drift


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--repeats", type=int, default=3, help="best of N runs")
    args = parser.parse_args()
    steps = round(args.seconds / TIME_STEP)
    print(f"{args.seconds:g} s simulated at h = {TIME_STEP * 1e3:g} ms ({steps} steps), "
          f"payload {PAYLOAD!r}, best of {args.repeats}")
    results = {}
    for label, moving in (("(a) arm alone, fixed base", False), ("(b) arm on the moving deck", True)):
        wall, drift = run(moving, args.seconds, args.repeats)
        results[moving] = wall
        print(f"{label:30s} wall {wall:6.2f} s  real-time factor {args.seconds / wall:6.2f}  "
              f"{wall / steps * 1e6:6.1f} us/step  (arm drift {drift:.1e})")
    print(f"deck cost: {results[True] / results[False]:.2f}x the fixed-base step")


if __name__ == "__main__":
    main()
