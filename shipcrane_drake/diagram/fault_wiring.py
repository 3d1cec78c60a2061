"""FaultWiring: the enabled faults' blocks inserted into the diagram being built.

The faults are configured in ``config/faults.py`` (the ``faults:`` section of
a scenario); each enabled fault adds its named block (systems/sensor_faults.py,
systems/wind_disturbance.py) between the sensor and the controllers, or
changes a model the diagram uses (the gravity model's payload mass, the
plant's friction drift). A fault that is off adds nothing.
"""

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable, ModelInstanceIndex

from shipcrane_drake.config.faults import FAULT_SIGNALS
from shipcrane_drake.diagram.logged_signals import log_port
from shipcrane_drake.systems.sensor_faults import (
    BaseSensorFaultBlock,
    EncoderFaultBlock,
    GyroFaultBlock,
    LoadCellFallback,
    LoadCellFaultBlock,
)
from shipcrane_drake.systems.wind_disturbance import WindDisturbance


class FaultWiring:
    """Inserts the enabled faults' blocks into a diagram being built.

    Each method takes the port the controller would read and returns the port
    to connect instead (the same one when that fault is off), so that
    ``build_diagram`` stays one line per insertion. The faults' extra logged
    signals (:data:`FAULT_SIGNALS`) are logged by :meth:`add_loggers`.
    """

    def __init__(self, builder, config):
        self.builder = builder
        self.faults = config.faults
        self.log_period_s = config.log_period_s
        self.period_s = config.controller_period_s
        self._log_requests = []  # (signal name, port); loggers are added by add_loggers

    def _group(self, name):
        return None if self.faults is None else getattr(self.faults, name)

    def _insert(self, name, block, **inputs):
        """Adds ``block`` named ``name``; connects each port of ``inputs`` to the input port of its keyword."""
        self.builder.AddNamedSystem(name, block)
        for input_name, port in inputs.items():
            self.builder.Connect(port, block.GetInputPort(input_name))
        return block

    def _log(self, name, port):
        assert name in FAULT_SIGNALS, name
        self._log_requests.append((name, port))

    def encoder(self, q_port):
        fault = self._group("encoder")
        if fault is None:
            return q_port
        block = self._insert("EncoderFault", EncoderFaultBlock(fault, self.period_s, seed=(self.faults.seed, 1)),
                             q=q_port)
        self._log("q_encoder", block.get_output_port(0))
        return block.get_output_port(0)

    def base_sensors(self, tilt_port, acceleration_port):
        fault = self._group("base_sensors")
        if fault is None:
            return tilt_port, acceleration_port
        block = self._insert("BaseSensorFault",
                             BaseSensorFaultBlock(fault, self.period_s, seed=(self.faults.seed, 2)),
                             base_tilt=tilt_port, base_acceleration=acceleration_port)
        tilt, acceleration = block.GetOutputPort("base_tilt"), block.GetOutputPort("base_acceleration")
        self._log("base_tilt_measured", tilt)
        self._log("base_acceleration_measured", acceleration)
        return tilt, acceleration

    def gyros(self, rate_port):
        """The rate gyros' reading (model-based feed-forward): faulted if ``base_sensors`` has gyro faults."""
        fault = self._group("base_sensors")
        if fault is None or not fault.has_gyro_fault():
            return rate_port
        block = self._insert("GyroFault", GyroFaultBlock(fault, self.period_s, seed=(self.faults.seed, 5)),
                             base_angular_velocity=rate_port)
        reading = block.get_output_port(0)
        self._log("base_angular_velocity_measured", reading)
        return reading

    def load_cells(self, force_port, tau_motor_port, joint_state_port, friction_parameters):
        """The torque loops' load-cell input: faulted and, if set, the fall-back."""
        fault = self._group("load_cells")
        if fault is None:
            return force_port
        block = self._insert("LoadCellFault", LoadCellFaultBlock(fault, self.period_s, seed=(self.faults.seed, 3)),
                             load_cell_force=force_port)
        reading, valid = block.GetOutputPort("load_cell_force"), block.GetOutputPort("valid")
        self._log("load_cell_measured", reading)
        self._log("load_cell_valid", valid)
        if not (fault.fallback and fault.dropout_joints):
            return reading
        fallback = self._insert("LoadCellFallback", LoadCellFallback(friction_parameters),
                                load_cell_force=reading, valid=valid, tau_motor=tau_motor_port,
                                joint_state=joint_state_port)
        self._log("load_cell_used", fallback.get_output_port(0))
        return fallback.get_output_port(0)

    def gravity_model(self, controller_model):
        """The gravity compensator's model: ``controller_model``, or it with the payload's mass or COM wrong."""
        fault = self._group("payload_model")
        if fault is None or not fault.changes_model():
            return controller_model
        return GravityModelWithMassError(controller_model, fault.mass_error, fault.com_offset_m)

    def friction_drift(self):
        """The JointFrictionPlant's drift (a FrictionDrift or None)."""
        return self._group("friction_drift")

    def wind(self, plant, arm):
        fault = self._group("wind")
        if fault is None:
            return
        body, point = wind_application(plant, arm)
        block = self._insert("WindDisturbance", WindDisturbance(fault, body.index(), point, seed=(self.faults.seed, 4)))
        self.builder.Connect(block.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
        self._log("wind_force", block.GetOutputPort("wind_force"))

    def add_loggers(self) -> dict:
        """VectorLogSinks of the faults' signals, name -> logger."""
        return {name: log_port(self.builder, name, port, self.log_period_s) for name, port in self._log_requests}


class GravityModelWithMassError:
    """A ControllerModel's G'(q) (Eq. 3.2) with the payload's mass x (1 + mass_error) at COM + com_offset_m.

    G'(q) = sum_b m_b J_b^T; the payload's term m_p J_p^T (J_p: Jacobian of
    its COM) is added ``mass_error`` times more. With a COM offset d (link-6
    frame) the payload's term is replaced: G' - m_p J_p(c)^T + (1 + e) m_p
    J_p(c + d)^T. Without a payload: unchanged. The payload's inertia does
    not enter G'. (A separate plant with the changed payload would be refused
    above 3000 lb, yet a belief may exceed it.)
    """

    def __init__(self, model, mass_error: float, com_offset_m=()):
        self.model = model
        self.mass_error = float(mass_error)
        self.com_offset_m = np.zeros(3) if len(com_offset_m) == 0 else np.asarray(com_offset_m, dtype=float)
        plant = model.plant
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._kv = JacobianWrtVariable.kV
        self._world = plant.world_frame()
        self._payload = None
        for i in range(plant.num_model_instances()):
            instance = ModelInstanceIndex(i)
            if plant.HasBodyNamed("payload", instance):
                body = plant.GetBodyByName("payload", instance)
                self._payload = (body.body_frame(), body.default_com(), body.default_mass())
        self.total_mass_kg = model.total_mass_kg + (0.0 if self._payload is None else mass_error * self._payload[2])

    def _com_jacobian(self, q, frame, point):
        return self._plant.CalcJacobianTranslationalVelocity(self._context, self._kv, frame, point, self._world,
                                                             self._world)

    def gravity_matrix(self, q):
        G = self.model.gravity_matrix(q)
        if self._payload is None:
            return G
        frame, com, mass = self._payload
        self._plant.SetPositions(self._context, q)
        J = self._com_jacobian(q, frame, com)
        if not np.any(self.com_offset_m):
            return G + (self.mass_error * mass) * J.T
        J_believed = self._com_jacobian(q, frame, np.asarray(com, dtype=float) + self.com_offset_m)
        return G - mass * J.T + ((1.0 + self.mass_error) * mass) * J_believed.T


def wind_application(plant, arm):
    """(body, point in body frame) where the wind acts: the payload's COM, else link 6's origin."""
    for i in range(plant.num_model_instances()):
        instance = ModelInstanceIndex(i)
        if plant.GetModelInstanceName(instance).startswith("payload_") and plant.HasBodyNamed("payload", instance):
            body = plant.GetBodyByName("payload", instance)
            return body, np.asarray(body.default_com(), dtype=float)
    frame = plant.GetFrameByName("end_effector", arm)
    return frame.body(), frame.GetFixedPoseInBodyFrame().translation()
