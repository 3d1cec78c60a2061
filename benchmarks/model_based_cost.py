"""What the model-based feed-forward costs per 1 ms step (issue 15).

(a) the ModelBasedFeedforward block alone (InverseDynamics on the rotating-base
    controller plant, two DiscreteDerivatives, the velocity feed-forward),
    its inputs changing every step, as in a run: microseconds per step
    (including the Python loop that sets the inputs, ~2-4 us);
(b) the whole diagram on the heavy-payload task's first two segments (A-B,
    B-C: 12 s), fixed base, ``controller: thesis`` against ``model_based``;
(c) the same on the moving deck (the ship-motion study's motion), where the
    rate gyros are read too.

Each case is timed ``--repeats`` times (best kept), alternating thesis and
model-based, in one process: compare the two columns of one sitting.

Usage: .venv/bin/python benchmarks/model_based_cost.py [--seconds 12] [--repeats 2]
"""

import argparse
import dataclasses
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from shipcrane_drake.diagram.simulate import simulate
from shipcrane_drake.model.ship_frames import thesis_ship_motion
from shipcrane_drake.scenarios.scenario import Variant, load_scenario
from shipcrane_drake.systems.model_based_feedforward import ModelBasedFeedforward
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

STEP_S = 1e-3


def block_cost_us(steps: int) -> float:
    """(a): us per step of the block alone, fed a new q-dot_d and w every step."""
    block = ModelBasedFeedforward(ARM, "heavy", STEP_S, velocity_gains=np.full(6, 1000.0))
    context = block.CreateDefaultContext()
    simulator = Simulator(block, context)
    q = ARM.pose("A")
    for name, value in (("q_desired", q), ("v_desired_filtered", np.zeros(6))):
        block.GetInputPort(name).FixValue(context, value)
    v_port, w_port = block.GetInputPort("v_desired"), block.GetInputPort("base_angular_velocity")
    out = block.GetOutputPort("tau_feedforward")
    start = time.perf_counter()
    for k in range(steps):
        v_port.FixValue(context, np.full(6, 1e-4 * k))
        w_port.FixValue(context, np.full(3, 1e-5 * k))
        simulator.AdvanceTo(k * STEP_S)
        out.Eval(context)
    return (time.perf_counter() - start) / steps * 1e6


def diagram_cost_us(controller: str, ship: bool, seconds: float) -> float:
    scenario = load_scenario("heavy-payload")
    config = scenario.diagram_config(Variant(controller=controller, max_segments=2))
    if ship:
        config = dataclasses.replace(config, ship_motion=thesis_ship_motion())
    result = simulate(config, duration_s=seconds)
    return result.wall_time_s / (result.sim_time_s / STEP_S) * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=12.0)
    parser.add_argument("--repeats", type=int, default=2, help="best of N runs")
    args = parser.parse_args()
    steps = round(args.seconds / STEP_S)
    print(f"(a) ModelBasedFeedforward alone: {min(block_cost_us(steps) for _ in range(args.repeats)):.1f} us/step")
    for label, ship in (("(b) fixed base", False), ("(c) moving deck", True)):
        best = {"thesis": float("inf"), "model_based": float("inf")}
        for _ in range(args.repeats):
            for controller in best:
                best[controller] = min(best[controller], diagram_cost_us(controller, ship, args.seconds))
        extra = best["model_based"] - best["thesis"]
        print(f"{label}, heavy A-B + B-C: thesis {best['thesis']:.0f} us/step, model_based "
              f"{best['model_based']:.0f} us/step (+{extra:.0f} us, {100 * extra / best['thesis']:+.0f} %)")


if __name__ == "__main__":
    main()
