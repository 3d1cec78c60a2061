"""StatusSampler: the arm's sensors as a servo link delivers them, one coherent sample per period.

In the one-process diagram the discrete MultibodyPlant steps in the
unrestricted-update phase, before the controllers' discrete updates at the
same instant: the controller's update at t_n reads the plant's state of
t_(n+1), as if its sample and its computation took no time. A controller
on its own computer (shipcrane_drake/hil/) cannot: it gets the sensors read
at t_n, after the arm's step to t_n, and its command acts from the arm's
next step.

This block makes the one-process diagram do the same
(``diagram.transport_delay_periods`` >= 1; diagram/cut.py): its unrestricted
update at t_n, computed with every other block's from the state before any
update at t_n, samples the status; the controllers read the sample. Its
output comes from its state (no feedthrough).

Input port:
    ``status`` (cut.STATUS_SIZE): the arm's status, cut.STATUS_FIELDS' units.
Output port:
    ``status_sample`` (cut.STATUS_SIZE): the status sampled at the last t_n.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class StatusSampler(LeafSystem):
    def __init__(self, size: int, period_s: float):
        super().__init__()
        self.size = int(size)
        self._input = self.DeclareVectorInputPort("status", BasicVector(self.size))
        self._index = self.DeclareDiscreteState(self.size)
        self.DeclareStateOutputPort("status_sample", self._index)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._sample)

    def _sample(self, context, state):
        state.get_mutable_discrete_state(self._index).SetFromVector(self._input.Eval(context))

    def prime(self, root_context) -> None:
        """Sets the sample to the status now (call once the arm and the controllers are initialized)."""
        context = self.GetMyMutableContextFromRoot(root_context)
        context.SetDiscreteState(self._index, np.asarray(self._input.Eval(context), dtype=float))
