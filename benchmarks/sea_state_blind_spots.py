"""How much Eq. 3.4's quasi-static compensation misses on an irregular deck (issue 16).

The compensator (Eq. 3.4) holds the arm against R(pitch, roll) g + a_ship:
gravity and the base's translational acceleration. It ignores the base's
rotational acceleration and the centrifugal/coriolis terms of its angular
velocity. With the arm held still at pose A (heavy payload), the inverse
dynamics of the whole plant (deck and arm) along the deck's motion give the
joint torques the arm needs; the same with the deck's angular velocity and
acceleration set to zero gives what Eq. 3.4 supplies. Their difference is the
blind spot, here as a fraction of the gravity torque at pose A, per motion:
the thesis's sinusoids, the default sea state (Tables 4.6-4.7 as
significant values) and sea states 4 and 5 through the generic RAOs.
Evaluated along the motion functions (no simulation).

Usage: .venv/bin/python benchmarks/sea_state_blind_spots.py [--seconds 600]
"""

import argparse

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from shipcrane_drake.model.manipulator import add_manipulator
from shipcrane_drake.model.sea_state import SeaStateSpec, WaveSpectrum
from shipcrane_drake.model.ship_deck import add_ship_deck
from shipcrane_drake.model.ship_frames import (
    ShipMotionSpec,
    deck_accelerations,
    deck_positions,
    deck_velocities,
    thesis_ship_motion,
)
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)


def blind_spot(spec, seconds: float, payload: str = "heavy", dt: float = 0.5):
    plant = MultibodyPlant(1e-3)
    deck = add_ship_deck(plant, ARM)
    arm = add_manipulator(plant, ARM, payload, base_parent_frame=deck.base_frame)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    q_arm = ARM.pose("A")
    plant.SetPositions(context, arm, q_arm)
    plant.SetVelocities(context, arm, np.zeros(6))
    arm_rows = np.array([plant.get_joint(plant.GetJointIndices(arm)[i]).velocity_start()
                         for i in range(len(plant.GetJointIndices(arm)))
                         if plant.get_joint(plant.GetJointIndices(arm)[i]).num_velocities() == 1])
    deck_rows = np.array([j.velocity_start() for j in deck.joints])
    t = np.arange(0.0, seconds, dt)
    q, v, a = deck_positions(spec, t), deck_velocities(spec, t), deck_accelerations(spec, t)
    plant.SetPositions(context, deck.model_instance, np.zeros(5))
    tau_g = plant.CalcGravityGeneralizedForces(context)[arm_rows]
    missing = np.zeros((len(t), len(arm_rows)))
    forces = MultibodyForces(plant)
    for n in range(len(t)):
        plant.SetPositions(context, deck.model_instance, q[:, n])
        out = []
        for rotation in (True, False):
            vd = np.zeros(plant.num_velocities())
            vd[deck_rows] = a[:, n] if rotation else np.r_[a[:3, n], 0.0, 0.0]
            vel = np.zeros(plant.num_velocities())
            vel[deck_rows] = v[:, n] if rotation else np.r_[v[:3, n], 0.0, 0.0]
            plant.SetVelocities(context, vel)
            out.append(plant.CalcInverseDynamics(context, vd, forces)[arm_rows])
        missing[n] = out[0] - out[1]
    scale = np.abs(tau_g).max()
    return np.abs(missing).max() / scale, np.sqrt((missing**2).mean(axis=0)).max() / scale


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=600.0)
    args = parser.parse_args()
    cases = {
        "thesis sinusoids (Tables 4.6-4.7)": thesis_ship_motion(),
        "sea state (a), Tables 4.6-4.7 significant": ShipMotionSpec(sea_state=SeaStateSpec(seed=1)),
        "sea state 4 (b), heading 150, generic RAOs": ShipMotionSpec(sea_state=SeaStateSpec(
            source="wave_spectrum", seed=1, wave=WaveSpectrum(sea_state_code=4))),
        "sea state 5 (b), heading 150, generic RAOs": ShipMotionSpec(sea_state=SeaStateSpec(
            source="wave_spectrum", seed=1, wave=WaveSpectrum(sea_state_code=5))),
    }
    print(f"missed torque (rotational acceleration + centrifugal/coriolis), heavy payload held at pose A, "
          f"{args.seconds:g} s of motion; fraction of the largest gravity torque at pose A")
    for label, spec in cases.items():
        peak, rms = blind_spot(spec, args.seconds)
        print(f"{label:45s} peak {peak:7.2%}   rms (worst joint) {rms:7.2%}")


if __name__ == "__main__":
    main()
