"""``shipcrane hil run``: both halves started on this host, their records merged into a run like ``shipcrane run``'s.

The arm and the controller are two child processes (``shipcrane hil arm``
and ``shipcrane hil controller``, with the same scenario arguments), on a
multicast URL with ``ttl=0`` and channel names of this run's own, so that
two runs on one host do not cross. Each writes its record (hil/processes.py)
into ``OUT/hil/``; this process reads both, merges the two halves' logs into
one ``SimulationResult`` and measures it as ``shipcrane run`` does
(``studies.run.run_study``'s ``simulator``). metrics.json gains a
``transport`` section.
"""

import os
import subprocess
import sys
import time
import uuid
from pathlib import Path

from shipcrane_drake.diagram.halves import DiagramParts
from shipcrane_drake.diagram.handles import DiagramHandles
from shipcrane_drake.diagram.simulate import SimulationResult
from shipcrane_drake.hil.processes import read_record
from shipcrane_drake.systems.runaway_monitor import RunStop

RECORD_FOLDER = "hil"


def channel_prefix_for_run() -> str:
    return f"RUN_{uuid.uuid4().hex[:8].upper()}_"


def _stop(record_stop):
    if record_stop is None:
        return None
    fields = {k: record_stop.get(k) for k in ("reason", "time_s", "joint", "signal", "value", "limit", "unit",
                                              "message")}
    fields["unit"] = fields["unit"] or ""
    fields["message"] = fields["message"] or ""
    return RunStop(**fields)


class TwoProcessSimulator:
    """``simulator(config, duration_s)`` for ``run_study``: runs the two halves as processes, merges their records."""

    def __init__(self, child_arguments: list[str], out: Path, clock: str, url: str, duration_s: float):
        self.child_arguments, self.out, self.clock, self.url = child_arguments, Path(out), clock, url
        self.duration_s = duration_s
        self.transport = None
        self.channel_prefix = channel_prefix_for_run()

    def _command(self, side: str) -> list[str]:
        return [sys.executable, "-m", "shipcrane_drake", "hil", side, *self.child_arguments, "--lcm", self.url,
                "--clock", self.clock, "--record", str(self.out / RECORD_FOLDER), "--channel-prefix",
                self.channel_prefix, "--duration", repr(self.duration_s)]

    def __call__(self, config, duration_s):
        folder = self.out / RECORD_FOLDER
        folder.mkdir(parents=True, exist_ok=True)
        for side in ("controller", "arm"):  # an earlier run's records must not pass for this one's
            for name in (f"{side}.json", f"{side}_logs.npz"):
                (folder / name).unlink(missing_ok=True)
        environment = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}
        start = time.perf_counter()
        children = [subprocess.Popen(self._command(side), env=environment) for side in ("controller", "arm")]
        try:
            codes = [child.wait() for child in children]
        except KeyboardInterrupt:
            for child in children:
                child.terminate()
            codes = [child.wait() for child in children]
        wall = time.perf_counter() - start
        for side, code in zip(("controller", "arm"), codes):
            if not (folder / f"{side}.json").is_file():
                raise RuntimeError(f"the {side} half ended with exit code {code} and wrote no record in {folder} "
                                   "(its messages are above)")
        arm, controller = read_record(folder, "arm"), read_record(folder, "controller")
        parts = DiagramParts.of(config)
        handles = DiagramHandles(config=config, plant=None, scene_graph=None, arm=None,
                                 controller_model=parts.controller_model, q0=parts.q0, systems={}, loggers={},
                                 gains=parts.gains, effective_inertia=parts.effective_inertia)
        stop = _stop(controller.stop) or _stop(arm.stop)
        self.transport = {"clock": self.clock, "url": self.url, "channel_prefix": self.channel_prefix,
                          "exit_codes": {"controller": codes[0], "arm": codes[1]},
                          "arm": {**arm.transport, "stop": arm.stop},
                          "controller": {**controller.transport, "stop": controller.stop}}
        return SimulationResult(config=config, handles=handles, signals={**arm.logs, **controller.logs},
                                sim_time_s=min(arm.sim_time_s, controller.sim_time_s or arm.sim_time_s),
                                wall_time_s=wall, completed=stop is None, stop_reason="" if stop is None else
                                stop.message, stop=stop)
