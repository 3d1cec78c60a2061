"""What the moving deck costs: real-time factor of 10 s at a 1 ms step.

(a) the arm with the heavy payload, base welded to the world;
(b) the same arm welded to the PD-driven deck of ``shipcrane_drake.model.ship_deck``,
    driven by ``thesis_ship_motion()`` (Tables 4.6-4.7).

Both hold pose A the same way: stiff PD-controlled arm actuators (SAP, so (a)
uses SAP too) plus the Eq. 3.4 holding torque computed from ``gravity_in_base``
(a constant upright field in (a), ``ShipMotionDriver``'s in (b)), so the difference is
the deck's five joints, their implicit PD terms and the driver.

Usage: .venv/bin/python benchmarks/ship_deck_cost.py [--seconds 10] [--repeats 3]
"""

import argparse
import time

import numpy as np
from pydrake.multibody.plant import DiscreteContactApproximation, MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource

from shipcrane_drake import add_manipulator
from shipcrane_drake.diagram.ship_wiring import connect_ship_motion
from shipcrane_drake.model.ship_deck import add_ship_deck
from shipcrane_drake.model.ship_frames import thesis_ship_motion
from shipcrane_drake.model.parameters import manipulator_parameters

TIME_STEP = 1e-3
PAYLOAD = "heavy"
ARM_KP, ARM_KD = 1e8, 1e6  # benchmark fixture: holds the arm still


class Eq34Holding(LeafSystem):
    """tau = -Gf(q_A) gravity_in_base (Eq. 3.4 at a fixed pose; Gf computed once)."""

    def __init__(self, q):
        super().__init__()
        plant = MultibodyPlant(0.0)
        add_manipulator(plant, PAYLOAD)
        plant.Finalize()
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, q)
        columns = []
        for axis in np.eye(3):
            plant.mutable_gravity_field().set_gravity_vector(axis)
            columns.append(plant.CalcGravityGeneralizedForces(context))
        self._G = np.array(columns).T
        self._field = self.DeclareVectorInputPort("gravity_in_base", 3)
        self.DeclareVectorOutputPort("tau", 6, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(-self._G @ self._field.Eval(context))


def build(moving: bool):
    spec = thesis_ship_motion()
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(TIME_STEP))
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    deck = add_ship_deck(plant) if moving else None
    arm = add_manipulator(plant, PAYLOAD, base_parent_frame=deck.base_frame if deck else None)
    for i in range(plant.num_actuators()):
        actuator = plant.get_joint_actuator(JointActuatorIndex(i))
        if actuator.model_instance() == arm:
            actuator.set_controller_gains(PdControllerGains(p=ARM_KP, d=ARM_KD))
    plant.Finalize()
    q_A = manipulator_parameters().pose("A")
    hold = builder.AddSystem(ConstantVectorSource(np.concatenate([q_A, np.zeros(6)])))
    builder.Connect(hold.get_output_port(), plant.get_desired_state_input_port(arm))
    if moving:
        field = connect_ship_motion(builder, plant, deck, spec).GetOutputPort("gravity_in_base")
    else:  # a fixed, upright base: the field is gravity
        upright = [0.0, 0.0, -manipulator_parameters().gravity_m_s2]
        field = builder.AddSystem(ConstantVectorSource(upright)).get_output_port()
    compensator = builder.AddSystem(Eq34Holding(q_A))
    builder.Connect(field, compensator.get_input_port())
    builder.Connect(compensator.get_output_port(), plant.get_actuation_input_port(arm))
    diagram = builder.Build()
    simulator = Simulator(diagram)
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
