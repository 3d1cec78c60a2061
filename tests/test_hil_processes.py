"""The controller and the arm as two processes over LCM on this host (hil/, `shipcrane hil`).

Each test uses channel names of its own (``--channel-prefix``), so tests in
parallel do not cross. Multicast with ttl=0 on 127.0.0.1's route; .ci/run
adds a route on ``lo`` if the machine has none.
"""

import json
import signal
import subprocess
import sys
import threading
import time
import uuid

import lcm
import numpy as np
import pytest

from shipcrane_drake.cli.main import main
from shipcrane_drake.hil.link import COMMAND_CHANNEL, DEFAULT_URL, STATUS_CHANNEL
from shipcrane_drake.lcmtypes.arm_command_t import arm_command_t
from shipcrane_drake.lcmtypes.arm_status_t import arm_status_t



def _multicast_works() -> bool:
    """A message published on the default URL comes back to this process (multicast loopback): the two
    halves can hear each other on this host."""
    try:
        probe, heard = lcm.LCM(DEFAULT_URL), []
    except Exception:  # noqa: BLE001 - no multicast socket at all
        return False
    channel = f"PROBE_{uuid.uuid4().hex}"
    probe.subscribe(channel, lambda name, data: heard.append(data))
    for _ in range(20):
        probe.publish(channel, b"ping")
        probe.handle_timeout(50)
        if heard:
            return True
    return False


pytestmark = pytest.mark.skipif(not _multicast_works(), reason="no multicast route on this machine: `ip route add "
                                "224.0.0.0/4 dev lo` as root adds one (.ci/run does)")

DURATION = "0.6"
SCENARIO = ["heavy-payload", "--variant", "compensated"]


def _prefix() -> str:
    return f"TEST_{uuid.uuid4().hex[:8].upper()}_"


def _half(side, folder, prefix, *extra):
    return subprocess.Popen([sys.executable, "-m", "shipcrane_drake", "hil", side, *SCENARIO, "--duration", DURATION,
                             "--record", str(folder), "--channel-prefix", prefix, "--no-warnings", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _record(folder, side):
    return json.loads((folder / f"{side}.json").read_text())


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The one-process run with one period of transport delay: what lockstep must equal."""
    out = tmp_path_factory.mktemp("reference")
    code = main(["run", *SCENARIO, "--duration", DURATION, "--no-plots", "--out", str(out),
                 "--set", "diagram.transport_delay_periods=1"])
    assert code == 1  # truncated: not complete
    with np.load(out / "timeseries.npz") as data:
        return {name: data[name] for name in data.files if not name.startswith("__")}


def _assert_same_logs(folder, reference):
    with np.load(folder / "timeseries.npz") as data:
        assert sorted(n for n in data.files if not n.startswith("__")) == sorted(reference)
        for name, values in reference.items():
            np.testing.assert_array_equal(data[name], values, err_msg=name)


def test_lockstep_run_equals_the_one_process_diagram_with_one_period_of_delay(tmp_path, reference, capsys):
    code = main(["hil", "run", *SCENARIO, "--duration", DURATION, "--no-plots", "--out", str(tmp_path)])
    assert code == 1  # truncated by --duration, as the reference
    _assert_same_logs(tmp_path, reference)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    transport = metrics["transport"]
    assert transport["clock"] == "lockstep" and transport["arm"]["stop"] is None
    assert transport["controller"]["commands_sent"] == 601  # the first command, then one per period of 0.6 s
    assert transport["arm"]["commands_received"]["new"] == 601
    assert "round trip status -> command" in capsys.readouterr().out


class Garbage(threading.Thread):
    """Publishes, on both channels, bytes that are no message, a message of the other type, and commands of
    another session (a foreign controller), until stopped."""

    def __init__(self, prefix):
        super().__init__(daemon=True)
        self.lcm, self.prefix, self.done, self.sent = lcm.LCM(DEFAULT_URL), prefix, threading.Event(), 0

    def run(self):
        foreign = arm_command_t()
        foreign.seq, foreign.status_seq, foreign.session_id, foreign.num_joints = 10**6, 10**6, 12345, 6
        foreign.tau_motor, foreign.mode = [1e4] * 6, arm_command_t.RUN
        status = arm_status_t()
        status.seq, status.num_joints, status.num_load_cells = 5, 6, 3
        status.q = status.v = [0.0] * 6
        status.load_cell_force, status.load_cell_valid = [0.0] * 3, [True] * 3
        status.base_tilt, status.base_angular_velocity, status.base_acceleration = [0.0] * 2, [0.0] * 3, [0.0] * 3
        rng = np.random.default_rng(0)
        while not self.done.is_set():
            for channel in (STATUS_CHANNEL, COMMAND_CHANNEL):
                self.lcm.publish(self.prefix + channel, rng.bytes(int(rng.integers(1, 200))))
            self.lcm.publish(self.prefix + STATUS_CHANNEL, foreign.encode())  # another type
            self.lcm.publish(self.prefix + COMMAND_CHANNEL, status.encode())  # another type
            self.lcm.publish(self.prefix + COMMAND_CHANNEL, foreign.encode())  # another session
            self.sent += 1
            time.sleep(0.005)


def test_garbage_and_a_foreign_controller_are_counted_and_dropped(tmp_path, reference):
    prefix = _prefix()
    garbage = Garbage(prefix)
    garbage.start()
    controller, arm = _half("controller", tmp_path, prefix), _half("arm", tmp_path, prefix)
    try:
        assert arm.wait(timeout=600) == 0, arm.stderr.read()
        assert controller.wait(timeout=60) == 0, controller.stderr.read()
    finally:
        garbage.done.set()
    assert garbage.sent > 10
    arm_record, controller_record = _record(tmp_path, "arm"), _record(tmp_path, "controller")
    received, status = arm_record["transport"]["commands_received"], controller_record["transport"]["status_received"]
    assert received["malformed"] > 0 and received["foreign"] > 0 and received["new"] == 601
    assert status["malformed"] > 0
    with np.load(tmp_path / "arm_logs.npz") as data:  # the foreign commands (1e4 N m) never reached the drives
        np.testing.assert_array_equal(data["joint_state"], reference["joint_state"])


def _wait_for_commands(prefix, count, processes, timeout_s=300.0) -> None:
    """Returns once the controller has sent ``count`` commands (the two halves are stepping)."""
    listener, seen = lcm.LCM(DEFAULT_URL), []
    listener.subscribe(prefix + COMMAND_CHANNEL, lambda channel, data: seen.append(arm_command_t.decode(data).seq))
    deadline = time.monotonic() + timeout_s
    while not seen or max(seen) < count:
        assert time.monotonic() < deadline, "the halves never got going"
        assert all(p.poll() is None for p in processes), [p.stderr.read() for p in processes]
        listener.handle_timeout(50)


def test_a_killed_controller_brakes_the_arm_and_the_arm_keeps_its_record(tmp_path):
    prefix = _prefix()
    controller = _half("controller", tmp_path, prefix, "--duration", "30")
    arm = _half("arm", tmp_path, prefix, "--duration", "30", "--command-timeout", "0.5")
    _wait_for_commands(prefix, 50, [controller, arm])
    controller.send_signal(signal.SIGKILL)
    controller.wait(timeout=60)
    assert arm.wait(timeout=120) == 3
    record = _record(tmp_path, "arm")
    assert record["stop"]["reason"] == "commands_stopped" and "braked" in record["stop"]["message"]
    assert 0.04 < record["sim_time_s"] < 30
    with np.load(tmp_path / "arm_logs.npz") as data:  # what ran is kept
        assert data["joint_state__t"][-1] == pytest.approx(record["sim_time_s"], abs=0.011)


def test_a_stopped_arm_makes_the_controller_hold_and_keep_its_record(tmp_path):
    prefix = _prefix()
    controller = _half("controller", tmp_path, prefix, "--duration", "30", "--status-timeout", "0.5")
    arm = _half("arm", tmp_path, prefix, "--duration", "30", "--command-timeout", "60")
    _wait_for_commands(prefix, 50, [controller, arm])
    arm.send_signal(signal.SIGSTOP)  # the arm hangs: no more status
    try:
        assert controller.wait(timeout=120) == 3
    finally:
        arm.send_signal(signal.SIGKILL)
        arm.wait(timeout=60)
    record = _record(tmp_path, "controller")
    assert record["stop"]["reason"] == "status_stopped" and "HOLD" in record["stop"]["message"]
    assert record["sim_time_s"] > 0.04


def test_ctrl_c_on_a_half_keeps_its_record(tmp_path):
    prefix = _prefix()
    controller = _half("controller", tmp_path, prefix, "--duration", "30")
    arm = _half("arm", tmp_path, prefix, "--duration", "30")
    _wait_for_commands(prefix, 50, [controller, arm])
    arm.send_signal(signal.SIGINT)
    assert arm.wait(timeout=120) == 130
    controller.send_signal(signal.SIGTERM)
    assert controller.wait(timeout=120) == 130
    assert _record(tmp_path, "arm")["stop"]["reason"] == "interrupted"
    assert _record(tmp_path, "controller")["stop"]["reason"] == "interrupted"


def test_no_answer_says_what_to_check(tmp_path):
    arm = _half("arm", tmp_path, _prefix(), "--handshake-timeout", "1")
    assert arm.wait(timeout=300) == 3
    record = _record(tmp_path, "arm")
    assert record["stop"]["reason"] == "no_controller"
    assert "ip route add 224.0.0.0/4 dev lo" in record["stop"]["message"]


@pytest.mark.parametrize("url, says", [
    ("udpm://239.255.76.67:7667?ttl=1", "ttl=1 sends the arm's commands beyond this host"),
    ("memq://", "memq:// delivers within one process only"),
    ("tcpq://localhost:7700", "only udpm:// URLs are supported"),
])
def test_a_url_that_would_leave_the_host_is_refused(url, says, capsys):
    assert main(["hil", "run", *SCENARIO, "--duration", DURATION, "--lcm", url]) == 2
    assert says in capsys.readouterr().err


def test_allow_network_lifts_the_ttl_refusal_only():
    from shipcrane_drake.hil.link import url_problems

    assert url_problems("udpm://239.255.76.67:7667?ttl=1", allow_network=True) == []
    assert url_problems("memq://", allow_network=True)


def test_a_realtime_run_accounts_for_every_period(tmp_path):
    """Paced by the wall clock: whether this machine holds 1 kHz or not, every period is in the record
    (a status each, a command or a stale period each, an overrun counted, the lag stated)."""
    code = main(["hil", "run", *SCENARIO, "--duration", "0.3", "--no-plots", "--out", str(tmp_path),
                 "--clock", "realtime", "--set", "diagram.friedland_park_inertia=apparent"])
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    arm = metrics["transport"]["arm"]
    assert code in (1, 3), metrics["transport"]  # truncated by --duration (1), or stopped: 1 kHz not held (3)
    periods = round(metrics["sim_time_s"] / 1e-3)
    assert periods >= 20, metrics["transport"]
    # the hello, one per period (and the one it stopped at); when the controller stops first, the arm goes on
    # publishing, one status per period without a new command, until it brakes: those periods are stale ones
    assert periods + 1 <= arm["status_sent"] <= periods + 2 + arm["stale_periods"], (periods, metrics["transport"])
    applied = arm["commands_received"]["new"]
    assert applied >= 1 and arm["stale_periods"] <= periods and 0 <= arm["missed_deadlines"] <= periods
    assert arm["lag_s"] >= 0.0
    assert metrics["transport"]["clock"] == "realtime"


def test_a_runaway_stop_over_lcm_is_the_one_process_stop(tmp_path):
    """The controller's monitor stops the run (a tight joint-error bound, at 0.18 s): it sends BRAKE, the arm
    ends at the same instant, and the logs and the stop record are the one-process run's."""
    tight = ["--set", "diagram.runaway.joint_error_limit_deg=0.05"]
    one = tmp_path / "one"
    assert main(["run", *SCENARIO, "--duration", "1", "--no-plots", "--out", str(one), *tight,
                 "--set", "diagram.transport_delay_periods=1"]) == 3
    two = tmp_path / "two"
    assert main(["hil", "run", *SCENARIO, "--duration", "1", "--no-plots", "--out", str(two), *tight]) == 3
    with np.load(one / "timeseries.npz") as data:
        reference = {name: data[name] for name in data.files if not name.startswith("__")}
    _assert_same_logs(two, reference)
    stops = [json.loads((folder / "metrics.json").read_text())["stop"] for folder in (one, two)]
    assert stops[0] == stops[1] and stops[0]["reason"] == "joint_tracking_error"
    assert json.loads((two / "hil" / "arm.json").read_text())["stop"]["reason"] == "controller_brake"
