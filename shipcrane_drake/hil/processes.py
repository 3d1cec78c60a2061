"""The two long-running halves over LCM: the arm process and the controller process.

Each runs its half of the diagram with its stepper (hil/stepping.py) and its
own ``lcm.LCM`` (hil/link.py); what each saw is its record
(:class:`HalfRecord`: the logs of its half and a transport section), written
when it ends for any reason (its run done, a watchdog, Ctrl-C, SIGTERM).

The handshake: the arm sends status seq 1, read before any command (its load
cells see a zero command); the controller adopts that status's session, sets
its blocks from it and answers with its first command (the one that holds
the arm at t = 0). Status seq n + 2 is then the arm's sensors at t_n, and the
command answering it is c_n.

Clocks:

- ``lockstep``: the arm waits for the command that answers each status,
  resending the status every ``resend_s`` and braking after
  ``command_timeout_s`` without an answer; the controller answers each
  status once (a resent status gets the same answer again). Deterministic:
  the logs are those of the one-process diagram with
  ``transport_delay_periods: 1``.
- ``realtime``: the arm steps on the wall clock, one controller period per
  period, applies the newest command of its session and counts each period
  that had none new (``stale_periods``) and each deadline it missed; the
  controller answers the newest status, stepping through the periods of any
  lost ones on the status it had.

Watchdogs: the arm brakes (ends its run, keeping its record) when no new
command came for ``command_timeout_s``, or when the controller says BRAKE
(its runaway monitor stopped) or HOLD; the controller commands HOLD and ends
when no new status came for ``status_timeout_s``.
"""

import dataclasses
import json
import signal
import time
from pathlib import Path
from typing import Optional

import numpy as np

from shipcrane_drake.files import atomic_write, write_json
from shipcrane_drake.hil.link import (
    BRAKE,
    COMMAND_CHANNEL,
    HOLD,
    MULTICAST_ROUTE_HELP,
    RUN,
    STATUS_CHANNEL,
    Receiver,
    new_session_id,
    pack_command,
    pack_status,
    status_vector,
)
from shipcrane_drake.hil.stepping import ArmStepper, ControllerStepper
from shipcrane_drake.lcmtypes.arm_command_t import arm_command_t
from shipcrane_drake.lcmtypes.arm_status_t import arm_status_t

LOCKSTEP, REALTIME = "lockstep", "realtime"
CLOCKS = (LOCKSTEP, REALTIME)
HELLO_SEQ = 1
WARMUP_PERIODS = 20  # the watchdogs wait handshake_timeout_s, not their own timeout, over the first periods


@dataclasses.dataclass
class LinkTiming:
    """Watchdog and retry times of the link, s (wall clock).

    Lockstep waits are for a dead or stuck peer, not for a late message: a
    half's first steps may compile its numba kernels (seconds on a fresh
    install), so :func:`default_timing` gives lockstep 10 s and realtime
    0.5 s (500 periods).
    """

    handshake_timeout_s: float = 20.0  # the other half's first message, and its first WARMUP_PERIODS
    # (the first steps of a half build its caches and may compile its kernels)
    command_timeout_s: float = 0.5  # arm: no new command for this long -> brake
    status_timeout_s: float = 0.5  # controller: no new status for this long -> hold
    resend_s: float = 0.05  # lockstep: resend an unanswered status after this long


def default_timing(clock: str) -> "LinkTiming":
    if clock == LOCKSTEP:
        return LinkTiming(command_timeout_s=10.0, status_timeout_s=10.0)
    return LinkTiming()


@dataclasses.dataclass
class HalfRecord:
    side: str
    clock: str
    transport: dict
    stop: Optional[dict]  # the half's own stop (a RunStop's fields, or a watchdog's), None: ran to the end
    sim_time_s: float
    logs: dict  # signal -> (t, values)

    def write(self, folder: Path) -> None:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        arrays = {}
        for name, (t, values) in self.logs.items():
            arrays[name], arrays[f"{name}__t"] = values, t
        atomic_write(folder / f"{self.side}_logs.npz", lambda stream: np.savez(stream, **arrays))
        write_json(folder / f"{self.side}.json", {"side": self.side, "clock": self.clock, "transport": self.transport,
                                                  "stop": self.stop, "sim_time_s": self.sim_time_s})


def read_record(folder: Path, side: str) -> HalfRecord:
    folder = Path(folder)
    meta = json.loads((folder / f"{side}.json").read_text())
    logs = {}
    with np.load(folder / f"{side}_logs.npz") as data:
        for name in data.files:
            if not name.endswith("__t"):
                logs[name] = (data[f"{name}__t"], data[name])
    return HalfRecord(side=side, clock=meta["clock"], transport=meta["transport"], stop=meta["stop"],
                      sim_time_s=meta["sim_time_s"], logs=logs)


def _stop_dict(stop) -> Optional[dict]:
    return None if stop is None else {k: v for k, v in dataclasses.asdict(stop).items()}


def _percentiles_us(samples) -> dict:
    if not samples:
        return {"count": 0}
    values = np.asarray(samples) * 1e6
    return {"count": int(values.size), "p50_us": float(np.percentile(values, 50)),
            "p99_us": float(np.percentile(values, 99)), "max_us": float(values.max())}


def _sigterm_as_interrupt():
    """SIGTERM and SIGINT both end a half cleanly (its record written), also where SIGINT was ignored
    (a process started in the background inherits that)."""
    def handler(signum, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)


def _handle(lcm_object, timeout_ms: int) -> None:
    """Handles the messages that arrive within ``timeout_ms``."""
    try:
        lcm_object.handle_timeout(timeout_ms)
    except OSError:  # a signal interrupted the wait (EINTR): its handler runs at the next line
        time.sleep(0)


def _drain(lcm_object) -> None:
    """Handles every message already waiting, without blocking."""
    for _ in range(10000):
        try:
            if lcm_object.handle_timeout(0) <= 0:
                return
        except OSError:
            return


def _wait(lcm_object, condition, timeout_s: float, on_tick=None, tick_s: float = 0.05) -> bool:
    """Handles messages until ``condition()`` or ``timeout_s``; ``on_tick`` every ``tick_s`` of waiting."""
    deadline = time.perf_counter() + timeout_s
    next_tick = time.perf_counter() + tick_s
    while not condition():
        now = time.perf_counter()
        if now >= deadline:
            return False
        _handle(lcm_object, max(1, int(1000 * min(deadline - now, next_tick - now, 0.05))))
        if on_tick is not None and time.perf_counter() >= next_tick:
            on_tick()
            next_tick = time.perf_counter() + tick_s
    return True


def run_arm(config, t_end: float, lcm_object, clock: str = LOCKSTEP, timing: Optional[LinkTiming] = None,
            channel_prefix: str = "", record_folder: Optional[Path] = None, progress=None) -> HalfRecord:
    """The arm half: its run to ``t_end`` s, over ``lcm_object``; returns (and writes) its record."""
    _sigterm_as_interrupt()
    timing = timing or default_timing(clock)
    stepper = ArmStepper(config)
    session = new_session_id()
    commands = Receiver(lcm_object, channel_prefix + COMMAND_CHANNEL, arm_command_t, session_id=session)
    status_channel = channel_prefix + STATUS_CHANNEL
    sent = {"status": 0, "resent": 0, "newest": 0}
    round_trips, stale, missed, stop = [], 0, 0, None
    published_at = {}
    start = None

    def publish(vector, seq):
        lcm_object.publish(status_channel, pack_status(vector, seq, stepper.context.get_time(), session))
        if seq > sent["newest"]:  # a resend is counted by its sender
            sent["status"], sent["newest"] = sent["status"] + 1, seq
            published_at[seq] = time.perf_counter()
            published_at.pop(seq - 10000, None)  # never answered: forgotten

    def on_answer(seq, wall_s):
        sent_s = published_at.pop(seq, None)
        if sent_s is not None:
            round_trips.append(wall_s - sent_s)

    commands.on_answer = on_answer
    answered = commands.answer

    try:
        hello = stepper.hello_status()

        def resend_hello():
            publish(hello, HELLO_SEQ)
            sent["resent"] += 1

        publish(hello, HELLO_SEQ)
        if not _wait(lcm_object, lambda: commands.answer(HELLO_SEQ) is not None, timing.handshake_timeout_s,
                     resend_hello, timing.resend_s):
            stop = {"reason": "no_controller", "time_s": 0.0,
                    "message": f"no controller answered within {timing.handshake_timeout_s:g} s; "
                               + MULTICAST_ROUTE_HELP}
            return _arm_record(stepper, clock, commands, sent, round_trips, stale, missed, stop, record_folder)
        first, _ = answered(HELLO_SEQ)
        stepper.start(np.asarray(first.tau_motor))
        applied_seq = first.seq
        steps = round(t_end / stepper.period_s)
        start = time.perf_counter()
        anchor, anchor_n = start, 0  # realtime: the wall-clock schedule's start (moved by an overrun)
        last_new_command = start
        for n in range(steps + 1):
            if not stepper.advance_to_sample():
                stop = _stop_dict(stepper.stop)
                break
            if n == steps:
                break
            seq = n + 2
            status = stepper.status()
            publish(status, seq)
            if not stepper.advance_past_sample():
                stop = _stop_dict(stepper.stop)
                break
            if clock == LOCKSTEP:
                def resend(vector=status, number=seq):
                    lcm_object.publish(status_channel, pack_status(vector, number, stepper.context.get_time() -
                                                                   0.5 * stepper.period_s, session))
                    sent["resent"] += 1

                timeout = timing.command_timeout_s if n >= WARMUP_PERIODS else timing.handshake_timeout_s
                if not _wait(lcm_object, lambda: commands.answer(seq) is not None, timeout, resend, timing.resend_s):
                    stop = {"reason": "commands_stopped", "time_s": stepper.sample_time(n),
                            "message": f"no command answered status {seq} within {timeout:g} s: the drives braked"}
                    break
                command, _ = answered(seq)
            else:
                # The period's end on the wall clock. A period whose work ran past it is an overrun,
                # counted; the schedule then restarts from now, so each overrun is counted once and the
                # run's total lag (lag_s) is reported, never hidden.
                deadline = anchor + (n + 1 - anchor_n) * stepper.period_s
                _drain(lcm_object)
                now = time.perf_counter()
                if now > deadline:
                    missed += 1
                    anchor, anchor_n = now, n + 1
                while time.perf_counter() < deadline:
                    _handle(lcm_object, max(0, int(1000 * (deadline - time.perf_counter()))))
                command = commands.newest
                if command is None or command.seq == applied_seq:
                    stale += 1
                    if n >= WARMUP_PERIODS and time.perf_counter() - last_new_command > timing.command_timeout_s:
                        stop = {"reason": "commands_stopped", "time_s": stepper.sample_time(n),
                                "message": f"no new command for {timing.command_timeout_s:g} s: the drives braked"}
                        break
                    continue
            last_new_command = time.perf_counter()
            applied_seq = command.seq
            if command.mode == BRAKE:
                # The controller's runaway monitor stopped at t_(n+1): the arm's record ends there too, as in
                # one process, with the last command the controller computed.
                stepper.set_command(np.asarray(command.tau_motor))
                stepper.advance_to_sample()
            if command.mode != RUN:
                stop = {"reason": "controller_brake" if command.mode == BRAKE else "controller_hold",
                        "time_s": stepper.sample_time(n),
                        "message": "the controller commanded " + ("BRAKE (its runaway monitor stopped the run)"
                                                                   if command.mode == BRAKE else "HOLD")}
                break
            stepper.set_command(np.asarray(command.tau_motor))
            if progress is not None and n % 1000 == 0:
                progress(stepper.sample_time(n), t_end, time.perf_counter() - start)
    except KeyboardInterrupt:
        stop = {"reason": "interrupted", "time_s": stepper.context.get_time(), "message": "interrupted"}
    wall_s = time.perf_counter() - start if start is not None else 0.0
    return _arm_record(stepper, clock, commands, sent, round_trips, stale, missed, stop, record_folder, wall_s)


def _arm_record(stepper, clock, commands, sent, round_trips, stale, missed, stop, folder, wall_s=0.0) -> HalfRecord:
    transport = {"status_sent": sent["status"], "status_resent": sent["resent"],
                 "commands_received": commands.summary(), "round_trip": _percentiles_us(round_trips),
                 "stale_periods": stale, "missed_deadlines": missed,
                 "lag_s": max(0.0, wall_s - stepper.context.get_time()) if clock == REALTIME else None}
    record = HalfRecord(side="arm", clock=clock, transport=transport, stop=stop,
                        sim_time_s=stepper.context.get_time(), logs=stepper.logs())
    if folder is not None:
        record.write(folder)
    return record


def run_controller(config, t_end: float, lcm_object, clock: str = LOCKSTEP, timing: Optional[LinkTiming] = None,
                   channel_prefix: str = "", record_folder: Optional[Path] = None) -> HalfRecord:
    """The controller half: answers the arm's statuses until ``t_end`` s; returns (and writes) its record."""
    _sigterm_as_interrupt()
    timing = timing or default_timing(clock)
    statuses = Receiver(lcm_object, channel_prefix + STATUS_CHANNEL, arm_status_t)
    command_channel = channel_prefix + COMMAND_CHANNEL
    counts = {"commands_sent": 0, "answers_resent": 0, "stale_periods": 0}
    compute, stop, stepper = [], None, None
    answers = {}  # status seq -> the encoded answer (a resent status gets it again)

    def send(payload, status_seq):
        answers[status_seq] = payload
        answers.pop(status_seq - 64, None)
        lcm_object.publish(command_channel, payload)
        counts["commands_sent"] += 1

    try:
        if not _wait(lcm_object, lambda: statuses.newest is not None, timing.handshake_timeout_s):
            stop = {"reason": "no_arm", "time_s": 0.0,
                    "message": f"no arm status within {timing.handshake_timeout_s:g} s; " + MULTICAST_ROUTE_HELP}
            return _controller_record(stepper, clock, statuses, counts, compute, stop, record_folder)
        hello = statuses.newest
        stepper = ControllerStepper(config, status_vector(hello))
        seq_out = 1
        send(pack_command(stepper.command(), seq_out, hello), hello.seq)
        steps = round(t_end / stepper.period_s)
        used_seq = hello.seq
        last = hello
        resent_for = [0]  # duplicates and repeats already answered again
        while stepper.steps < steps:
            def resend_old():
                # The arm resent a status already answered (a duplicate): the answer was lost, send it again.
                seen = statuses.tracker.counts
                if seen.duplicate + seen.repeat > resent_for[0] and used_seq in answers:
                    resent_for[0] = seen.duplicate + seen.repeat
                    lcm_object.publish(command_channel, answers[used_seq])
                    counts["answers_resent"] += 1

            timeout = timing.status_timeout_s if stepper.steps >= WARMUP_PERIODS else timing.handshake_timeout_s
            if not _wait(lcm_object, lambda: statuses.newest.seq > used_seq, timeout, resend_old, 0.01):
                send(pack_command(stepper.command(), seq_out + 1, last, HOLD), last.seq)
                stop = {"reason": "status_stopped", "time_s": stepper.sample_time(stepper.steps),
                        "message": f"no new status for {timeout:g} s after seq {used_seq}: commanded HOLD"}
                break
            status = statuses.newest
            # Periods whose status was lost: stepped on the status the controller had (realtime only).
            while clock == REALTIME and status.seq - 2 > stepper.steps and stepper.steps < steps:
                counts["stale_periods"] += 1
                if not stepper.step(status_vector(last)):
                    break
            tic = time.perf_counter()
            ok = stepper.step(status_vector(status))
            compute.append(time.perf_counter() - tic)
            used_seq, last = status.seq, status
            seq_out += 1
            if not ok:
                stop = _stop_dict(stepper.stop)
                send(pack_command(stepper.command(), seq_out, status, BRAKE), status.seq)
                break
            send(pack_command(stepper.command(), seq_out, status), status.seq)
    except KeyboardInterrupt:
        stop = {"reason": "interrupted", "time_s": 0.0 if stepper is None else stepper.context.get_time(),
                "message": "interrupted"}
    return _controller_record(stepper, clock, statuses, counts, compute, stop, record_folder)


def _controller_record(stepper, clock, statuses, counts, compute, stop, folder) -> HalfRecord:
    transport = {**counts, "status_received": statuses.summary(), "compute_per_period": _percentiles_us(compute)}
    record = HalfRecord(side="controller", clock=clock, transport=transport, stop=stop,
                        sim_time_s=0.0 if stepper is None else stepper.context.get_time(),
                        logs={} if stepper is None else stepper.logs())
    if folder is not None:
        record.write(folder)
    return record
