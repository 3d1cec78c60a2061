"""DiscreteJointController: what the digital joint controllers share.

The joint PID (Eq. 2.10-2.12), the load-cell torque loops (Eq. 3.11-3.14)
and the Friedland-Park estimators (Eq. 3.15-3.22) are each a digital
controller of n joints with:

* one periodic discrete update every period T, at t = kT (offset 0), on the
  inputs sampled at that instant;
* two discrete-state groups: the main output (n values, its own group, so it
  is a Drake state output port: no Python call when it is read, and no direct
  feedthrough) and the block's internal state (laid out by the block; its
  other outputs are slices of it, with the internal group as their only
  prerequisite).

The torque loops and the estimators also share the optional inputs of the
contact mode (Sec. 3.7): ``friction_feedforward`` (n) and ``contact_mode`` (1).
"""

from pydrake.systems.framework import LeafSystem

from shipcrane_drake.systems._arguments import own_context


class DiscreteJointController(LeafSystem):
    """Base of the digital joint controllers (see the module docstring).

    A subclass calls, in its ``__init__`` after ``super().__init__()`` and its
    argument checks: :meth:`_declare_state` (before its ports), then its input
    ports (:meth:`_declare_contact_mode_inputs` among them if it has a contact
    mode), :meth:`_declare_internal_output` for each output read from the
    internal state, ``DeclareStateOutputPort(name, self._output_index)`` for
    the main output, and :meth:`_declare_update`; it defines
    ``_update(context, discrete_state)``.
    """

    def _declare_state(self, num_joints: int, period_s: float, parts, flags: int) -> list:
        """The two state groups; the internal one holds ``parts`` (their sizes, in
        order) then ``flags`` values. Returns the parts' slices, then the flags'."""
        self._n = num_joints
        self._period = period_s
        self._output_index = self.DeclareDiscreteState(num_joints)
        slices, start = [], 0
        for size in list(parts) + [flags]:
            slices.append(slice(start, start + size))
            start += size
        self._internal_index = self.DeclareDiscreteState(start)
        # The indices the per-period code passes to pydrake, as plain ints:
        # pybind11 converts a DiscreteStateIndex object on every call (~0.3 us).
        self._output_slot, self._internal_slot = int(self._output_index), int(self._internal_index)
        return slices

    def _declare_contact_mode_inputs(self) -> None:
        """The contact mode's optional inputs: ``friction_feedforward`` (n), ``contact_mode`` (1)."""
        self._feedforward = self.DeclareVectorInputPort("friction_feedforward", self._n)
        self._contact = self.DeclareVectorInputPort("contact_mode", 1)
        self._zeros = [0.0] * self._n

    def _read_contact_mode(self, context):
        """(feed-forward connected, its n values (zeros if not), in contact) as sampled now.

        Unconnected, ``contact_mode`` means no contact; >= 0.5 means contact.
        """
        has_ff = self._feedforward.HasValue(context)
        ff = self._feedforward.Eval(context).tolist() if has_ff else self._zeros
        contact = bool(self._contact.HasValue(context) and self._contact.Eval(context)[0] >= 0.5)
        return has_ff, ff, contact

    def _declare_internal_output(self, name: str, part: slice) -> None:
        """An output port of n values: the slice ``part`` of the internal state."""
        internal = self._internal_slot

        def calc(context, output):
            output.set_value(context.get_discrete_state(internal).value()[part])

        self.DeclareVectorOutputPort(name, self._n, calc, {self.discrete_state_ticket(self._internal_index)})

    def _internal_state(self, context):
        """The internal state group's values (a read-only view, no copy)."""
        return context.get_discrete_state(self._internal_slot).get_value()

    def _update_buffers(self, discrete_state):
        """(main output, internal state) of the update buffer, writable views: a kernel fills them in place.

        Drake fills the buffer with the current discrete state before it calls
        the update (``LeafSystem::DispatchDiscreteVariableUpdateHandler``), so
        the internal view holds the state before the update too: a kernel
        reads it from there and writes the new state over it (each kernel
        reads a joint's slots before it writes them). That spares the
        context's state view, a pybind11 call per update
        (tests/test_fast_paths.py checks the pre-filled buffer).
        """
        return (discrete_state.get_mutable_value(self._output_slot),
                discrete_state.get_mutable_value(self._internal_slot))

    def _declare_update(self) -> None:
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)

    @property
    def num_joints(self) -> int:
        return self._n

    @property
    def period_s(self) -> float:
        return self._period

    def _own_context(self, context):
        """This system's context, given it or a root context containing it."""
        return own_context(self, context)
