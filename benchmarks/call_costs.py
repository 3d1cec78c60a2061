"""Issue 17: where a block's own microseconds go, call by call, and pydrake's dispatch floor per block.

Three tables, one process, one sitting (ratios within it are what compare):

1. **pydrake's dispatch per Python block**: a Simulator stepping N Python
   LeafSystems, each with one empty 1 ms periodic discrete update and one
   discrete state group (nothing else in the diagram), for N = 0, 1, 2, 4, 8:
   the slope is what one more Python block costs per step before it does any
   work (Drake's event collection, the C++ -> Python call, the update buffer's
   copy and swap).
2. **the price of each pybind11 call a block makes**, timed in a loop on the
   real diagram (the heavy payload holding pose A): an input port's ``Eval``
   (a cache hit, as inside an update), ``HasValue``, the update buffer's
   ``get_mutable_value(i)``, ``value(i)`` and ``set_value(i, x)``, and a numba
   kernel's call with 2 and with 8 array arguments.
3. **each kernel block's update, called directly** (its inputs cache hits, its
   update buffer pre-filled as Drake fills it), next to the sum of the calls
   of table 2 it cannot avoid (its inputs, its buffers, its kernel call): what
   is left above that sum is its arithmetic and Python glue.

The goal of issue 17 (<= 4 us per block above its dispatch) is compared with
table 3's direct update times.

Usage:
    .venv/bin/python benchmarks/call_costs.py
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

REPEATS = 5
LOOPS = 20000
STEP_S = 1e-3


def best_us(fn, *args, loops=LOOPS, repeats=REPEATS) -> float:
    """Best-of-``repeats`` mean time of ``fn(*args)`` in microseconds."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(loops):
            fn(*args)
        best = min(best, (time.perf_counter() - t0) / loops)
    return 1e6 * best


# --------------------------------------------------------------------------
# 1. the dispatch of an empty Python update
# --------------------------------------------------------------------------
class EmptyUpdate(LeafSystem):
    """One 6-value state group and a periodic update that does nothing."""

    def __init__(self):
        super().__init__()
        self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(STEP_S, 0.0, self._update)

    def _update(self, context, discrete_state):
        pass


def dispatch_us_per_step(blocks: int, seconds: float = 3.0) -> float:
    builder = DiagramBuilder()
    # A C++ 1 ms update, so that N = 0 still steps every 1 ms (no Python call).
    source = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
    hold = builder.AddSystem(ZeroOrderHold(STEP_S, 6))
    builder.Connect(source.get_output_port(), hold.get_input_port())
    for _ in range(blocks):
        builder.AddSystem(EmptyUpdate())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.2)  # warm-up
    best = float("inf")
    for _ in range(3):
        t0, start = time.perf_counter(), simulator.get_context().get_time()
        simulator.AdvanceTo(start + seconds)
        best = min(best, (time.perf_counter() - t0) / (seconds / STEP_S))
    return 1e6 * best


# --------------------------------------------------------------------------
# 2. and 3. on the real diagram
# --------------------------------------------------------------------------
@njit(cache=False)
def _two(a, b):  # pragma: no cover - compiled
    return a[0] + b[0]


@njit(cache=False)
def _eight(a, b, c, d, e, f, g, h):  # pragma: no cover - compiled
    return a[0] + h[0]


def _held_diagram():
    from shipcrane_drake.config.diagram_config import DiagramConfig
    from shipcrane_drake.diagram.builder import build_diagram

    diagram, handles = build_diagram(DiagramConfig(payload="heavy"), logging=False)
    simulator = Simulator(diagram)
    handles.initialize(diagram, simulator.get_mutable_context())
    simulator.Initialize()
    simulator.AdvanceTo(0.5)  # every block past its start-up branch
    return diagram, handles, simulator.get_context()


def _subsystem(diagram, path: str):
    system = diagram
    for name in path.split("/"):
        system = system.GetSubsystemByName(name)
    return system


# The calls each block's update makes (read from its _update): input Evals,
# buffer views and writes, HasValue checks, kernel calls by argument count.
BLOCKS = {
    "JointPidController": {"eval": 2, "mutable_value": 2, "kernel8": 1},
    "TorqueController": {"eval": 2, "has_value": 2, "mutable_value": 2, "kernel8": 1},
    "FriedlandParkEstimator": {"eval": 2, "has_value": 2, "mutable_value": 2, "kernel8": 1},
    "GravityShipCompensator": {"eval": 1, "set_value": 1, "kernel8": 1},  # the chain kernel, then a 6x3 matmul
    "ResolvedRateIK": {"eval": 2, "value": 2, "set_value": 4},  # holding: the memo's result written back
    "JointFrictionPlant/friction_elements": {"eval": 2, "mutable_value": 2, "kernel8": 1},
}


def call_prices(diagram, context) -> dict:
    pid = _subsystem(diagram, "JointPidController")
    pid_context = pid.GetMyContextFromRoot(context)
    port = pid.GetInputPort("q_measured")
    fp = _subsystem(diagram, "FriedlandParkEstimator")
    fp_context = fp.GetMyContextFromRoot(context)
    contact = fp.GetInputPort("contact_mode")
    buffer = pid.AllocateDiscreteVariables()
    buffer.SetFrom(pid_context.get_discrete_state())
    values = np.zeros(buffer.get_vector(0).size())
    a = np.zeros(6)
    _two(a, a), _eight(a, a, a, a, a, a, a, a)
    return {
        "eval": best_us(port.Eval, pid_context),
        "has_value": best_us(contact.HasValue, fp_context),
        "mutable_value": best_us(buffer.get_mutable_value, 0),
        "value": best_us(buffer.value, 0),
        "set_value": best_us(buffer.set_value, 0, values),
        "kernel2": best_us(_two, a, a),
        "kernel8": best_us(_eight, a, a, a, a, a, a, a, a),
    }


def direct_update_us(diagram, context, path: str) -> float:
    block = _subsystem(diagram, path)
    sub = block.GetMyContextFromRoot(context)
    buffer = block.AllocateDiscreteVariables()

    def update():
        buffer.SetFrom(sub.get_discrete_state())  # as Drake pre-fills it
        block._update(sub, buffer)

    refill = best_us(buffer.SetFrom, sub.get_discrete_state(), loops=LOOPS // 4)
    return best_us(update, loops=LOOPS // 4) - refill


def main() -> None:
    print("1. pydrake's dispatch of an empty Python periodic update (1 ms), Simulator.AdvanceTo")
    counts = (0, 1, 2, 4, 8)
    steps = {n: dispatch_us_per_step(n) for n in counts}
    for n in counts:
        print(f"   {n} block(s): {steps[n]:7.2f} us/step")
    slope = np.polyfit(counts, [steps[n] for n in counts], 1)[0]
    print(f"   -> {slope:.2f} us per Python block per step, before the block does anything")

    diagram, _, context = _held_diagram()
    prices = call_prices(diagram, context)
    print("\n2. one call's price (heavy payload holding pose A; best of 5 x 20000)")
    for name, label in (("eval", "InputPort.Eval (cache hit)"), ("has_value", "InputPort.HasValue"),
                        ("mutable_value", "DiscreteValues.get_mutable_value(i)"),
                        ("value", "DiscreteValues.value(i)"), ("set_value", "DiscreteValues.set_value(i, x)"),
                        ("kernel2", "numba kernel, 2 array arguments"),
                        ("kernel8", "numba kernel, 8 array arguments")):
        print(f"   {label:40s} {prices[name]:6.2f} us")

    print("\n3. each block's update called directly (inputs cached), against the calls it cannot avoid")
    print(f"   {'block':40s} {'update us':>9s} {'its calls us':>12s} {'the rest':>9s}  calls")
    for path, calls in BLOCKS.items():
        update = direct_update_us(diagram, context, path)
        floor = sum(prices[name] * count for name, count in calls.items())
        text = ", ".join(f"{count} {name}" for name, count in calls.items())
        print(f"   {path:40s} {update:9.2f} {floor:12.2f} {update - floor:9.2f}  {text}")
    print(f"\n   goal of issue 17: <= 4 us per block above its dispatch ({slope:.1f} us, table 1)")


if __name__ == "__main__":
    main()
