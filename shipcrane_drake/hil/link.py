"""The LCM link between the two halves: URL checks, message packing, and receivers that count what arrives.

Transport: the ``lcm`` package's own ``LCM`` object (the PyPI package that
ships ``lcm-gen``). Drake's ``LcmSubscriberSystem`` keeps one message per
channel, the oldest: at 1 kHz over UDP multicast a DrakeLcm subscriber saw
1895 of 2000 messages where the ``lcm`` package's handler saw all 2000
(../shared/design/arms-and-hil.md), so each half here runs its own loop
and handles every message itself: it can then use the newest by ``seq`` and
count every stale, duplicated, lost, malformed or foreign one.

Who may command the arm: LCM has no authentication. The default URL has
``ttl=0`` (this host only); a URL that would leave the host is refused
unless ``allow_network`` (docs/hardware.md: a real installation needs an
isolated network). The arm draws a random ``session_id`` when it starts and
sends it in every status; the controller echoes it, and the arm drops (and
counts) any command that carries another.
"""

import dataclasses
import random
import time
import urllib.parse

import numpy as np

from shipcrane_drake.diagram.cut import COMMAND_SIZE, STATUS_SIZE, status_slices
from shipcrane_drake.errors import ConfigError
from shipcrane_drake.hil.sequence import NEW, SequenceTracker
from shipcrane_drake.lcmtypes.arm_command_t import arm_command_t
from shipcrane_drake.lcmtypes.arm_status_t import arm_status_t

DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"
STATUS_CHANNEL = "SHIPCRANE_ARM_STATUS"
COMMAND_CHANNEL = "SHIPCRANE_ARM_COMMAND"
RUN, HOLD, BRAKE = arm_command_t.RUN, arm_command_t.HOLD, arm_command_t.BRAKE
NUM_JOINTS = 6
MULTICAST_ROUTE_HELP = ("check the multicast route: `ip route get 239.255.76.67` must name a device; on one "
                        "host, `ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo` (as root) adds one")


def url_problems(url: str, allow_network: bool) -> list[str]:
    """What is wrong with an LCM URL for the two halves (empty: usable)."""
    parsed = urllib.parse.urlparse(url)
    if parsed.scheme == "memq":
        return ["--lcm: memq:// delivers within one process only; the two halves run in two (use udpm://)"]
    if parsed.scheme != "udpm":
        return [f"--lcm {url!r}: only udpm:// URLs are supported (e.g. {DEFAULT_URL})"]
    query = urllib.parse.parse_qs(parsed.query)
    try:
        ttl = int(query.get("ttl", ["0"])[-1])
    except ValueError:
        return [f"--lcm {url!r}: ttl must be an integer"]
    if ttl != 0 and not allow_network:
        return [f"--lcm {url!r}: ttl={ttl} sends the arm's commands beyond this host, and LCM has no "
                "authentication: anything on that network could command the arm. Use ttl=0, or say "
                "--allow-network on an isolated network (docs/hardware.md)"]
    if parsed.port is None:
        return [f"--lcm {url!r}: give the port (e.g. {DEFAULT_URL})"]
    return []


def check_url(url: str, allow_network: bool) -> None:
    problems = url_problems(url, allow_network)
    if problems:
        raise ConfigError(problems)


def new_session_id() -> int:
    return random.SystemRandom().getrandbits(62) + 1


def pack_status(status: np.ndarray, seq: int, t_s: float, session_id: int, load_cell_valid=None) -> bytes:
    """An arm_status_t of the status vector (cut.STATUS_FIELDS) at simulated time ``t_s``."""
    parts = status_slices()
    message = arm_status_t()
    message.utime = int(round(t_s * 1e6))
    message.seq = int(seq)
    message.session_id = int(session_id)
    message.num_joints = NUM_JOINTS
    joint_state = status[parts["joint_state"]]
    message.q, message.v = list(joint_state[:NUM_JOINTS]), list(joint_state[NUM_JOINTS:])
    force = status[parts["load_cell_force"]]
    message.num_load_cells = len(force)
    message.load_cell_force = list(force)
    message.load_cell_valid = [True] * len(force) if load_cell_valid is None else [bool(v) for v in load_cell_valid]
    message.base_tilt = list(status[parts["base_tilt"]])
    message.base_angular_velocity = list(status[parts["base_angular_velocity"]])
    message.base_acceleration = list(status[parts["base_acceleration"]])
    return message.encode()


def status_vector(message: arm_status_t) -> np.ndarray:
    """The status vector (cut.STATUS_FIELDS' order) of a received arm_status_t."""
    parts = status_slices()
    vector = np.empty(STATUS_SIZE)
    vector[parts["joint_state"]] = list(message.q) + list(message.v)
    vector[parts["base_tilt"]] = message.base_tilt
    vector[parts["base_acceleration"]] = message.base_acceleration
    vector[parts["base_angular_velocity"]] = message.base_angular_velocity
    vector[parts["load_cell_force"]] = message.load_cell_force
    return vector


def pack_command(command: np.ndarray, seq: int, status: arm_status_t, mode: int = RUN) -> bytes:
    """An arm_command_t answering ``status`` (its utime, seq and session)."""
    message = arm_command_t()
    message.utime, message.status_seq, message.session_id = status.utime, status.seq, status.session_id
    message.seq = int(seq)
    message.num_joints = COMMAND_SIZE
    message.tau_motor = [float(v) for v in command]
    message.mode = int(mode)
    return message.encode()


@dataclasses.dataclass
class ChannelRecord:
    """What one half received on one channel."""

    malformed: int = 0  # not decodable as the channel's type (garbage, another type)
    foreign: int = 0  # another session's (arm: commands not from the controller it handshook with)
    wrong_size: int = 0  # the right type, with a joint count other than the arm's

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


class Receiver:
    """Every message on one channel, decoded, checked and classified by ``seq``.

    ``session_id``: the only one accepted (the arm's own, for commands);
    None: the first message's is adopted (the controller adopts the arm's).
    Messages kept: the newest new one (:attr:`newest`) and, for commands,
    each by the status it answers (:meth:`answer`, the last 4096), so that
    lockstep can wait for a given one. ``on_answer(status_seq, wall_s)``, if
    set, is called for the first answer to each status (round trips).
    """

    def __init__(self, lcm_object, channel: str, message_type, session_id=None):
        self.channel, self.type = channel, message_type
        self.session_id = session_id
        self.tracker = SequenceTracker()
        self.record = ChannelRecord()
        self.newest = None
        self.newest_wall_s = None
        self._answers = {}  # status_seq -> (message, wall time received)
        self.on_answer = None  # commands: called (status_seq, wall time) for the first answer to each status
        self.subscription = lcm_object.subscribe(channel, self._handle)

    def _handle(self, channel, data):
        try:
            message = self.type.decode(data)
        except Exception:  # noqa: BLE001 - garbage or another type on the channel: counted, dropped
            self.record.malformed += 1
            return
        if self.session_id is None:
            self.session_id = message.session_id
        if message.session_id != self.session_id:
            self.record.foreign += 1
            return
        if message.num_joints != NUM_JOINTS or message.seq < 1:
            self.record.wrong_size += 1
            return
        now = time.perf_counter()
        kind = self.tracker.receive(message.seq)
        if self.type is arm_command_t:
            if message.status_seq not in self._answers and self.on_answer is not None:
                self.on_answer(message.status_seq, now)
            self._answers.setdefault(message.status_seq, (message, now))
            if len(self._answers) > 4096:
                self._answers.pop(min(self._answers))
        if kind == NEW:
            self.newest, self.newest_wall_s = message, now

    def answer(self, status_seq: int):
        """(the command answering status ``status_seq``, wall time received), or None."""
        return self._answers.get(status_seq)

    def summary(self) -> dict:
        return {**self.tracker.counts.as_dict(), **self.record.as_dict()}
