"""Contact mode (Sec. 3.7): when the adaptive estimators must be switched off.

In contact with a rigid environment the Friedland-Park estimators would take
the contact force for friction and wind up (Sec. 3.7). During the contact
intervals they are frozen and their compensation is replaced by a friction
model fitted to their earlier estimates (Eq. 4.3, Fig. 3.10).

* ``ContactModeSchedule``: 1 inside the given time intervals, else 0.
* ``FittedFrictionFeedforward``: the compensation torque of the fitted model,
  +(1 + s1 |q-dot|)(s2 + s3 |tau| + s4 tau^2) sgn(q-dot), i.e. minus the
  friction of Eq. 4.3, for joints 4-6.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from shipcrane_drake.model.friction import torque_dependent_friction


class ContactModeSchedule(LeafSystem):
    """Contact flag over time.

    Args:
        intervals_s: [[start, end], ...] in seconds.

    Output port:
        contact_mode (1): 1 inside an interval [start, end), else 0.
    """

    def __init__(self, intervals_s):
        super().__init__()
        intervals = np.asarray(intervals_s, dtype=float).reshape(-1, 2)
        if not np.all(np.isfinite(intervals)) or np.any(intervals[:, 1] <= intervals[:, 0]):
            raise ValueError(
                f"ContactModeSchedule: intervals_s = {intervals_s} must be [start, end] pairs with end > start"
            )
        self.intervals = intervals
        self._pairs = tuple(map(tuple, intervals.tolist()))  # plain floats, read every step
        self.DeclareVectorOutputPort(
            "contact_mode", 1, self._calc, prerequisites_of_calc={self.time_ticket()}
        )

    def in_contact(self, t: float) -> bool:
        return any(start <= t < end for start, end in self._pairs)

    def _calc(self, context, output: BasicVector):
        output.SetAtIndex(0, 1.0 if self.in_contact(context.get_time()) else 0.0)


class FittedFrictionFeedforward(LeafSystem):
    """Feed-forward friction compensation from a fitted Eq. 4.3 model (Fig. 3.10).

    Args:
        sigma: per joint served, [sigma1, sigma2, sigma3, sigma4] (n x 4).

    Input ports:
        v_measured (n): joint velocity, rad/s.
        tau_motor (n): commanded motor torque, N m.
    Output port:
        friction_feedforward (n): compensation torque to add, N m (signed).
    """

    def __init__(self, sigma):
        super().__init__()
        sigma = np.asarray(sigma, dtype=float)
        if sigma.ndim != 2 or sigma.shape[1] != 4 or not np.all(np.isfinite(sigma)) or np.any(sigma < 0):
            raise ValueError(
                f"FittedFrictionFeedforward: sigma = {sigma.tolist()} must be n rows of 4 "
                "finite, non-negative numbers [sigma1, sigma2, sigma3, sigma4]"
            )
        self.sigma = sigma.T.copy()  # 4 x n
        n = sigma.shape[0]
        self._v = self.DeclareVectorInputPort("v_measured", n)
        self._tau = self.DeclareVectorInputPort("tau_motor", n)
        self.DeclareVectorOutputPort(
            "friction_feedforward", n, self._calc, {self.all_input_ports_ticket()})

    def _calc(self, context, output: BasicVector):
        friction = torque_dependent_friction(self._v.Eval(context), self._tau.Eval(context), *self.sigma)
        output.SetFromVector(-friction)
