"""WindDisturbance: the drag of a gusty wind on the payload (Sec. 1.2.3)."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem


class WindDisturbance(LeafSystem):
    """A random horizontal wind force on one body (faults.WindFault).

    Sec. 1.2.3: wind "is almost always present to some degree and exerts a
    disturbance on the manipulator and its payload"; the thesis gives no
    model, so: quasi-steady drag F = 1/2 rho Cd A |u| u along the wind
    direction, with the wind speed u = U + g, g a first-order gust process
    (Ornstein-Uhlenbeck) sampled every ``update_period_s``::

        g[k+1] = a g[k] + sqrt(1 - a^2) sigma n[k],  a = exp(-T / tau),

    stationary with rms sigma and correlation time tau (the start g[0] is
    drawn from the stationary law). Seeded, reseeded at initialization.

    Output ports:
        spatial_forces: a list of one ExternallyAppliedSpatialForce (the
            plant's applied_spatial_force input), force at ``point_in_body``.
        wind_force (3): the force, N, world coordinates.
    """

    def __init__(self, fault, body_index, point_in_body, seed):
        super().__init__()
        self.fault = fault
        self.body_index = body_index
        self.point_in_body = np.asarray(point_in_body, dtype=float)
        heading = math.radians(fault.direction_deg)
        self.direction = np.array([math.cos(heading), math.sin(heading), 0.0])
        self.drag = 0.5 * fault.air_density_kg_m3 * fault.drag_coefficient * fault.area_m2  # N / (m/s)^2
        self.decay = math.exp(-fault.update_period_s / fault.gust_time_constant_s)
        self._seed = list(seed)
        self._rng = np.random.default_rng(self._seed)
        self._gust_index = self.DeclareDiscreteState(1)
        self.DeclareInitializationDiscreteUpdateEvent(self._start)
        self.DeclarePeriodicDiscreteUpdateEvent(fault.update_period_s, 0.0, self._update)
        state = {self.discrete_state_ticket(self._gust_index)}
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_forces, state)
        self.DeclareVectorOutputPort("wind_force", 3, self._calc_force, state)

    def force(self, gust: float) -> np.ndarray:
        speed = self.fault.mean_speed_m_s + gust
        return self.drag * abs(speed) * speed * self.direction

    def _start(self, context, state):
        self._rng = np.random.default_rng(self._seed)
        state.set_value(self._gust_index, [self.fault.gust_std_m_s * self._rng.standard_normal()])

    def _update(self, context, state):
        gust = context.get_discrete_state(self._gust_index).value()[0]
        sigma = self.fault.gust_std_m_s
        new = self.decay * gust + math.sqrt(1.0 - self.decay**2) * sigma * self._rng.standard_normal()
        state.set_value(self._gust_index, [new])

    def _gust(self, context) -> float:
        return context.get_discrete_state(self._gust_index).value()[0]

    def _calc_force(self, context, output):
        output.set_value(self.force(self._gust(context)))

    def _calc_forces(self, context, output):
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self.body_index
        applied.p_BoBq_B = self.point_in_body
        applied.F_Bq_W = SpatialForce(np.zeros(3), self.force(self._gust(context)))
        output.set_value([applied])
