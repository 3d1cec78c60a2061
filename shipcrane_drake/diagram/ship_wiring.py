"""connect_ship_motion: the ShipMotionDriver wired to the plant's ship deck."""


from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.primitives import ConstantVectorSource

from shipcrane_drake.model.ship_deck import ShipDeck
from shipcrane_drake.model.ship_frames import ShipMotionSpec
from shipcrane_drake.systems.ship_motion_driver import ShipMotionDriver


def connect_ship_motion(
    builder,
    plant: MultibodyPlant,
    deck: ShipDeck,
    spec: ShipMotionSpec,
    *,
    name: str = "ship_motion",
    weight_feedforward: bool = True,
) -> ShipMotionDriver:
    """Adds a ShipMotionDriver and wires it to the finalized ``plant``.

    Connects ``deck_desired_state`` to the ship's desired-state input, the
    deck joints' state and accelerations to the driver's sensors and, with
    ``weight_feedforward``, a constant :meth:`ShipDeck.weight_feedforward` to the
    ship's actuation input (leave that port to this function). The sensors
    read the deck's joints: weld the arm's ``base`` to ``deck.base_frame``
    with the identity, so the deck frame is the base frame.
    """
    driver = builder.AddSystem(ShipMotionDriver(spec, plant.time_step()))
    driver.set_name(name)
    builder.Connect(
        driver.GetOutputPort("deck_desired_state"),
        plant.get_desired_state_input_port(deck.model_instance),
    )
    builder.Connect(
        plant.get_state_output_port(deck.model_instance), driver.GetInputPort("deck_state")
    )
    builder.Connect(
        plant.get_generalized_acceleration_output_port(deck.model_instance),
        driver.GetInputPort("deck_acceleration"),
    )
    if weight_feedforward:
        source = builder.AddSystem(ConstantVectorSource(deck.weight_feedforward(plant)))
        source.set_name(f"{name}_weight_feedforward")
        builder.Connect(
            source.get_output_port(), plant.get_actuation_input_port(deck.model_instance)
        )
    return driver
