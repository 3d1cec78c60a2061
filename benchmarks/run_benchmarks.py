"""Speed of the full control diagram against the plant alone, and where the time goes.

One run prints:

* (a) hold pose A, heavy payload, fixed base (default 20 s simulated);
* (b) the same on the PD-driven ship deck with ``thesis_ship_motion()``;
* (c) a Cartesian move, ``CommandSegment(mode="cartesian", duration_s=5,
  translation_m=[0, 0.1, 0.2])``, fixed base;
* (d) the plant ALONE: the same MultibodyPlant (arm + heavy payload via
  ``add_manipulator``, its SceneGraph, the same time step and discrete solver
  as the diagram's plant, read from a built diagram), on the same base (fixed,
  or the ``add_ship_deck`` deck driven by its ShipMotionDriver), with the
  actuation fixed to the gravity-holding torque at pose A;

each with simulated and wall seconds, real-time factor, microseconds per step,
peak RSS and RSS growth during the run (each case runs in a fresh process, so
the peaks do not mix), and the diagram/plant speed ratio against the plant
alone on the same base. The diagrams run through ``simulation.simulate`` (with
its loggers), as a user runs them; wall time excludes building.

Then a per-block breakdown of (a)-(c) from a profiled run: every Python
callback (discrete updates, output-port and cache calculations) of every
Python LeafSystem is timed (exclusive of the nested callbacks of other
systems that its port evaluations trigger), per simulated step, leaving out
the first simulated second (warm-up). "rest" is the profiled run's wall time
minus the blocks': the plant, Drake's framework, the C++ primitives, the
loggers and the C++ -> Python dispatch of the callbacks. The timing wrappers
add ~0.5 us per callback, mostly to "rest". ``--details`` lists each callback.

Wall times on a shared machine vary by tens of percent from run to run: the
timing table is the best of ``--repeats`` runs; compare versions by running
this script on each, or better, alternately.

Usage:
    .venv/bin/python benchmarks/run_benchmarks.py            # 20 s holds, best of 2
    .venv/bin/python benchmarks/run_benchmarks.py --quick    # 4 s holds, 1 repeat
    .venv/bin/python benchmarks/run_benchmarks.py --details  # per-callback lines
    .venv/bin/python benchmarks/run_benchmarks.py --scenarios  # every bundled scenario vs its plant
"""

import argparse
import collections
import multiprocessing
import os
import resource
import sys
import time
import weakref

import numpy as np

CASES = ("a_hold_fixed", "b_hold_ship", "c_cartesian_move", "d_plant_fixed", "d_plant_ship")
LABELS = {
    "a_hold_fixed": "(a) hold pose A, fixed base",
    "b_hold_ship": "(b) hold pose A, ship motion",
    "c_cartesian_move": "(c) Cartesian move, fixed base",
    "d_plant_fixed": "(d) plant alone, fixed base",
    "d_plant_ship": "(d) plant alone, ship deck",
}
PLANT_OF = {"a_hold_fixed": "d_plant_fixed", "b_hold_ship": "d_plant_ship", "c_cartesian_move": "d_plant_fixed"}
MOVE_S = 5.0


# --------------------------------------------------------------------------
# Cases (run in a worker process)
# --------------------------------------------------------------------------
def _config(case):
    from shipcrane_drake.config.diagram_config import DiagramConfig
    from shipcrane_drake.model.ship_frames import thesis_ship_motion
    from shipcrane_drake.config.commands import CommandSegment

    if case.startswith("scenario:"):
        from shipcrane_drake.scenarios.scenario import load_scenario

        scenario = load_scenario(case.split(":", 1)[1])
        return scenario.diagram_config(scenario.variants[0])
    if case.startswith("plant:"):
        # The plant alone, with the base and payload of a scenario's first run.
        return _config("scenario:" + case.split(":", 1)[1])

    if case in ("a_hold_fixed", "d_plant_fixed"):
        return DiagramConfig(payload="heavy")
    if case in ("b_hold_ship", "d_plant_ship"):
        return DiagramConfig(payload="heavy", ship_motion=thesis_ship_motion())
    if case == "c_cartesian_move":
        move = CommandSegment(mode="cartesian", duration_s=MOVE_S, translation_m=[0.0, 0.1, 0.2])
        return DiagramConfig(payload="heavy", commands=[move])
    raise ValueError(case)


def _rss_kb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024


def _build_plant_alone(config):
    """The diagram's plant (same model, step, solver, base) with a constant holding torque."""
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from shipcrane_drake import add_manipulator
    from shipcrane_drake.diagram.builder import build_diagram
    from shipcrane_drake.model.parameters import physical_constants
    from shipcrane_drake.diagram.ship_wiring import connect_ship_motion
    from shipcrane_drake.model.ship_deck import add_ship_deck

    # The solver the diagram's plant uses (whatever diagram/builder.py chooses).
    _, reference = build_diagram(config, logging=False)
    approximation = reference.plant.get_discrete_contact_approximation()

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, config.plant_time_step_s)
    deck = add_ship_deck(plant, config.arm_model()) if config.ship_motion is not None else None
    arm = add_manipulator(
        plant, config.arm_model(), config.payload_choice(), base_parent_frame=deck.base_frame if deck else None
    )
    plant.set_discrete_contact_approximation(approximation)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -physical_constants().gravity_m_s2])
    plant.Finalize()
    q0 = config.start_configuration()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, arm, q0)
    tau_hold = plant.GetVelocitiesFromArray(arm, -plant.CalcGravityGeneralizedForces(context))
    source = builder.AddSystem(ConstantVectorSource(tau_hold))
    builder.Connect(source.get_output_port(), plant.get_actuation_input_port(arm))
    if deck is not None:
        connect_ship_motion(builder, plant, deck, config.ship_motion, name="ShipMotionDriver")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, arm, q0)
    if deck is not None:
        deck.set_state(plant, plant_context, config.ship_motion, 0.0)
    simulator.Initialize()
    info = {
        "solver": str(approximation).split(".")[-1],
        "drift": lambda: float(np.abs(plant.GetPositions(plant_context, arm) - q0).max()),
    }
    return simulator, info


def _advance(simulator, t_end, chunk_s=1.0, on_chunk=None):
    """Like simulation.simulate: AdvanceTo in 1 s chunks. Returns wall seconds."""
    start = time.perf_counter()
    t = 0.0
    while t < t_end - 1e-12:
        t = min(t + chunk_s, t_end)
        simulator.AdvanceTo(t)
        if on_chunk is not None:
            on_chunk()
    return time.perf_counter() - start


def run_case(case, seconds, profile=False, floor=False):
    """One timing (or profiled) run of ``case``; returns a dict of numbers.

    ``floor``: every Python block's discrete update is made empty (issue 17's
    "floor": the same diagram and its dispatch, none of the blocks' work).
    """
    import gc

    if floor:
        install_floor()
    timings = install_profiler() if profile else None
    config = _config(case)
    result = {"case": case, "step_s": config.plant_time_step_s}
    gc.collect()
    if case.startswith(("d_", "plant:")):
        simulator, info = _build_plant_alone(config)
        rss0 = _rss_kb()
        marks = []
        wall = _advance(simulator, seconds, on_chunk=lambda: marks.append(_rss_kb()))
        rss_after_1s = marks[0] if marks else rss0
        sim = simulator.get_context().get_time()
        result.update(solver=info["solver"], note=f"arm drift {info['drift']():.1e} (no controller)")
    else:
        from shipcrane_drake.diagram.simulate import simulate

        rss0 = _rss_kb()
        marks = []
        warm = {}

        def progress(t, t_end, wall):
            marks.append(_rss_kb())
            if timings is not None and not warm and t < t_end:
                # Profiles leave out the first simulated second (first-step
                # allocations and cache fills).
                warm.update(t=t, wall=wall, blocks={k: list(v) for k, v in timings.items()})

        run = simulate(config, duration_s=seconds, progress=progress)
        rss_after_1s = marks[0] if marks else rss0
        wall, sim = run.wall_time_s, run.sim_time_s
        if warm:
            wall, sim = wall - warm["wall"], sim - warm["t"]
            for key, (n, total) in warm["blocks"].items():
                timings[key][0] -= n
                timings[key][1] -= total
        result.update(solver=run.handles.discrete_solver, note="")
    result.update(
        sim_s=sim,
        wall_s=wall,
        steps=round(sim / config.plant_time_step_s),
        peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        rss_growth_mb=(_rss_kb() - rss0) / 1024.0,
        rss_growth_after_1s_mb=(_rss_kb() - rss_after_1s) / 1024.0,
    )
    if timings is not None:
        result["blocks"] = {key: (n, total) for key, (n, total) in timings.items()}
    return result


# --------------------------------------------------------------------------
# Per-block profiler: wraps the callbacks of every Python LeafSystem
# --------------------------------------------------------------------------
def install_profiler():
    """Patches LeafSystem's Declare* methods so that each callback is timed.

    Must run before the systems are built. Returns {(system, kind): [calls, s]}
    filled while simulating (exclusive times: a callback's nested callbacks of
    other systems are subtracted from it).
    """
    # Import everything that binds onto LeafSystem first (pydrake refuses to
    # add overloads to a patched attribute later).
    import pydrake.all  # noqa: F401
    from pydrake.systems import framework

    import shipcrane_drake.diagram.builder  # noqa: F401
    import shipcrane_drake.diagram.simulate  # noqa: F401

    timings = collections.defaultdict(lambda: [0, 0.0])
    stack = []
    clock = time.perf_counter

    def wrap(system, fn, kind, what=""):
        ref = weakref.ref(system) if system is not None else None
        label = []
        callback = what or getattr(fn, "__name__", "?")

        def timed(*args):
            if not label:
                s = ref() if ref is not None else None
                name = _path_name(s) if s is not None else "?"
                label.append((name, kind, callback))
            t0 = clock()
            stack.append(0.0)
            try:
                return fn(*args)
            finally:
                inclusive = clock() - t0
                child = stack.pop()
                entry = timings[label[0]]
                entry[0] += 1
                entry[1] += inclusive - child
                if stack:
                    stack[-1] += inclusive

        return timed

    def patch(method_name, arg_index, kwarg, kind):
        original = getattr(framework.LeafSystem, method_name)

        def declare(self, *args, **kwargs):
            # Output ports are named by the port, events by the callback.
            what = str(args[0]) if kind == "outputs" and args else ""
            if kwarg in kwargs:
                kwargs[kwarg] = wrap(self, kwargs[kwarg], kind, what)
            elif len(args) > arg_index and callable(args[arg_index]):
                args = list(args)
                args[arg_index] = wrap(self, args[arg_index], kind, what)
            return original(self, *args, **kwargs)

        setattr(framework.LeafSystem, method_name, declare)

    patch("DeclarePeriodicDiscreteUpdateEvent", 2, "update", "update")
    patch("DeclarePeriodicUnrestrictedUpdateEvent", 2, "update", "update")
    patch("DeclarePeriodicPublishEvent", 2, "publish", "update")
    patch("DeclarePerStepDiscreteUpdateEvent", 0, "update", "update")
    patch("DeclareVectorOutputPort", 2, "calc", "outputs")
    patch("DeclareAbstractOutputPort", 2, "calc", "outputs")

    original_producer = framework.ValueProducer

    def producer(*args, **kwargs):
        calc = kwargs.get("calc")
        if calc is not None:
            kwargs["calc"] = wrap(getattr(calc, "__self__", None), calc, "outputs",
                                  "cache " + getattr(calc, "__name__", "?"))
        return original_producer(*args, **kwargs)

    framework.ValueProducer = producer
    return timings


def install_floor():
    """Patches LeafSystem so that every periodic/per-step update callback declared afterwards does nothing.

    Drake still dispatches each event into Python (the callback is called and
    returns at once), so a run measures the diagram's cost with the blocks'
    own work and input evaluations removed: the floor of this design. The
    state keeps its initial values (the holding torques), so the arm holds.
    """
    import pydrake.all  # noqa: F401
    from pydrake.systems import framework

    import shipcrane_drake.diagram.builder  # noqa: F401
    import shipcrane_drake.diagram.simulate  # noqa: F401

    def empty(*args):
        return None

    def patch(method_name, arg_index, kwarg):
        original = getattr(framework.LeafSystem, method_name)

        def declare(self, *args, **kwargs):
            if kwarg in kwargs:
                kwargs[kwarg] = empty
            elif len(args) > arg_index and callable(args[arg_index]):
                args = list(args)
                args[arg_index] = empty
            return original(self, *args, **kwargs)

        setattr(framework.LeafSystem, method_name, declare)

    patch("DeclarePeriodicDiscreteUpdateEvent", 2, "update")
    patch("DeclarePeriodicUnrestrictedUpdateEvent", 2, "update")
    patch("DeclarePerStepDiscreteUpdateEvent", 0, "update")


def _path_name(system):
    """The system's path below the root diagram ("JointFrictionPlant/friction_elements")."""
    parts = [p for p in system.GetSystemPathname().split("::") if p]
    if len(parts) > 1:
        return "/".join(parts[1:])
    return system.get_name() or type(system).__name__


# --------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------
def _in_process(case, seconds, profile=False, floor=False):
    """Runs ``run_case`` in a fresh (spawned) process: clean RSS, no cross-talk."""
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        return pool.apply(run_case, (case, seconds, profile, floor))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 s holds, 3 s profiles, 1 repeat")
    parser.add_argument("--seconds", type=float, default=None, help="simulated s of (a), (b), (d) [20]")
    parser.add_argument("--repeats", type=int, default=None, help="best of N timing runs [2]")
    parser.add_argument("--profile-seconds", type=float, default=None,
                        help="profiled run length, of which the first second is warm-up [6]")
    parser.add_argument("--no-profile", action="store_true")
    parser.add_argument("--details", action="store_true", help="per-callback lines in the breakdown")
    parser.add_argument("--scenarios", type=float, nargs="?", const=10.0, default=None, metavar="SECONDS",
                        help="instead: every bundled scenario's first run, its first SECONDS [10] "
                             "simulated, against the plant alone with the same base and payload")
    args = parser.parse_args(argv)
    if args.scenarios is not None:
        return scenario_table(args.scenarios, args.repeats or 1)
    hold_s = args.seconds if args.seconds is not None else (4.0 if args.quick else 20.0)
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 2)
    prof_s = args.profile_seconds if args.profile_seconds is not None else (3.0 if args.quick else 6.0)
    move_s = min(MOVE_S, hold_s)

    import pydrake

    print(f"pydrake {pydrake.__version__ if hasattr(pydrake, '__version__') else '?'}, "
          f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs; "
          f"best of {repeats}, each run in a fresh process")
    results = {}
    for case in CASES:
        seconds = move_s if case == "c_cartesian_move" else hold_s
        best = None
        for _ in range(repeats):
            r = _in_process(case, seconds)
            if best is None or r["wall_s"] < best["wall_s"]:
                best = r
        results[case] = best

    header = (f"{'case':32s} {'solver':8s} {'sim s':>6s} {'wall s':>7s} {'RTF':>7s} "
              f"{'us/step':>8s} {'vs plant':>8s} {'peak RSS':>9s} {'RSS +':>7s} {'after 1 s':>9s}")
    print()
    print(header)
    print("-" * len(header))
    for case in CASES:
        r = results[case]
        us = r["wall_s"] / r["steps"] * 1e6
        rtf = r["sim_s"] / r["wall_s"]
        ratio = ""
        if case in PLANT_OF:
            p = results[PLANT_OF[case]]
            ratio = f"{(p['wall_s'] / p['steps']) / (r['wall_s'] / r['steps']):7.2f}x"
        print(f"{LABELS[case]:32s} {r['solver']:8s} {r['sim_s']:6.1f} {r['wall_s']:7.2f} {rtf:6.1f}x "
              f"{us:8.1f} {ratio:>8s} {r['peak_rss_mb']:7.0f}MB {r['rss_growth_mb']:5.1f}MB "
              f"{r['rss_growth_after_1s_mb']:7.2f}MB"
              + (f"  {r['note']}" if r["note"] else ""))
    print("RTF: real-time factor (simulated s per wall s). vs plant: diagram speed / plant-alone "
          "speed on the same base (1.0 = as fast as the plant alone).\n"
          "RSS +: resident-set growth over the run (first-step allocations, logs); after 1 s: the "
          "growth from the end of the first simulated second on: the diagrams' 20 loggers\n"
          "store ~0.1 MB per simulated second (more while their buffers double), the plant alone "
          "logs nothing; a leak would show as more.")

    # The floor: the same diagrams with every Python update empty (issue 17).
    print()
    print("Floor: the same diagram, every Python block's update empty (its dispatch kept); "
          "full - floor = the blocks' own work")
    print(f"  {'case':32s} {'full us/step':>12s} {'floor us/step':>13s} {'full - floor':>12s} "
          f"{'floor vs plant':>14s}")
    for case in ("a_hold_fixed", "b_hold_ship", "c_cartesian_move"):
        seconds = move_s if case == "c_cartesian_move" else hold_s
        best = None
        for _ in range(repeats):
            r = _in_process(case, seconds, floor=True)
            if best is None or r["wall_s"] < best["wall_s"]:
                best = r
        full = results[case]["wall_s"] / results[case]["steps"] * 1e6
        floor_us = best["wall_s"] / best["steps"] * 1e6
        plant = results[PLANT_OF[case]]
        plant_us = plant["wall_s"] / plant["steps"] * 1e6
        print(f"  {LABELS[case]:32s} {full:12.1f} {floor_us:13.1f} {full - floor_us:12.1f} "
              f"{plant_us / floor_us:13.2f}x")

    if args.no_profile:
        return results
    for case in ("a_hold_fixed", "b_hold_ship", "c_cartesian_move"):
        seconds = min(prof_s, MOVE_S) if case == "c_cartesian_move" else prof_s
        r = _in_process(case, seconds, profile=True)
        steps = r["steps"]
        per_system = collections.defaultdict(dict)
        details = collections.defaultdict(list)
        for (name, kind, callback), (n, total) in r["blocks"].items():
            calls, us = per_system[name].get(kind, (0.0, 0.0))
            per_system[name][kind] = (calls + n / steps, us + total / steps * 1e6)
            details[name].append((total / steps * 1e6, n / steps, callback))
        total_us = r["wall_s"] / steps * 1e6
        blocks_us = sum(v[1] for d in per_system.values() for v in d.values())
        print()
        print(f"Per-block cost, {LABELS[case]} (profiled {r['sim_s']:g} s after 1 s of warm-up, "
              f"{total_us:.1f} us/step with the timing wrappers)")
        line = f"  {'system':38s} {'updates/step':>12s} {'us':>6s} {'outputs/step':>13s} {'us':>6s} {'total us':>9s}"
        print(line)
        print("  " + "-" * (len(line) - 2))
        order = sorted(per_system, key=lambda s: -sum(v[1] for v in per_system[s].values()))
        for name in order:
            d = per_system[name]
            u_n, u_us = d.get("update", (0.0, 0.0))
            o_n, o_us = d.get("outputs", (0.0, 0.0))
            print(f"  {name:38s} {u_n:12.2f} {u_us:6.1f} {o_n:13.2f} {o_us:6.1f} {u_us + o_us:9.1f}")
            if args.details:
                for us, calls, callback in sorted(details[name], reverse=True):
                    print(f"      {callback:46s} {calls:5.2f}/step {us:6.1f} us")
        print(f"  {'Python blocks, sum':38s} {'':12s} {'':6s} {'':13s} {'':6s} {blocks_us:9.1f}")
        print(f"  {'rest (plant, framework, C++)':38s} {'':12s} {'':6s} {'':13s} {'':6s} "
              f"{total_us - blocks_us:9.1f}")
    return results


def scenario_table(seconds, repeats):
    """Each bundled scenario (first run, first ``seconds``) against its plant alone."""
    from shipcrane_drake.scenarios.scenario import bundled_scenarios

    names = sorted(bundled_scenarios())
    print(f"Each bundled scenario's first run, {seconds:g} s simulated, "
          f"best of {repeats}, each run in a fresh process; plant alone: same plant, base and "
          "payload, constant holding torque")
    header = (f"{'scenario':22s} {'base':5s} {'sim s':>6s} {'wall s':>7s} {'RTF':>7s} {'us/step':>8s} "
              f"{'peak RSS':>9s} {'plant us/step':>13s} {'plant RTF':>9s} {'vs plant':>8s}")
    print()
    print(header)
    print("-" * len(header))
    results = {}
    for name in names:
        best = {}
        for kind in ("scenario", "plant"):
            for _ in range(repeats):
                r = _in_process(f"{kind}:{name}", seconds)
                if kind not in best or r["wall_s"] < best[kind]["wall_s"]:
                    best[kind] = r
        d, p = best["scenario"], best["plant"]
        d_us, p_us = d["wall_s"] / d["steps"] * 1e6, p["wall_s"] / p["steps"] * 1e6
        base = "ship" if _config(f"scenario:{name}").ship_motion is not None else "fixed"
        print(f"{name:22s} {base:5s} {d['sim_s']:6.1f} {d['wall_s']:7.2f} {d['sim_s'] / d['wall_s']:6.1f}x "
              f"{d_us:8.1f} {d['peak_rss_mb']:7.0f}MB {p_us:13.1f} {p['sim_s'] / p['wall_s']:8.1f}x "
              f"{p_us / d_us:7.2f}x")
        results[name] = best
    print("vs plant: diagram speed / plant-alone speed (1.0 = as fast as the plant alone).")
    return results


if __name__ == "__main__":
    main()
