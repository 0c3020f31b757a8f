"""What a user does by the book or by habit loses no data and leaves nothing behind.

The launch scripts as a user starts them (each makes its own private network namespace inside
the test's), stopped by SIGTERM to the script and by Ctrl-C (SIGINT to the whole foreground
process group): every process they started is gone when they return and every recording reads
back whole. The fleet's plants write three distinct files, each with its own namespace's
topics. /clock has one type, and exists only in sim time. Road samples without a stamp (what
`ros2 topic pub` sends) all apply. Two nodes given one record.path: the second refuses, the
first's recording is untouched. A change of real_time_factor to 0 at run time loses nothing.
"""

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from conftest import ROOT, STALL_S, log_progress, loop_status, spin_for, spin_until, wait_exit, wait_until
from _recording import half_car, mcap_messages
from diagnostic_msgs.msg import DiagnosticArray
from half_car_msgs.msg import RoadProfile
from rcl_interfaces.msg import Parameter, ParameterValue, ParameterType
from test_node_params import set_each



from conftest import processes_with


def record_info(path):
    p = half_car("record-info", "--json", path, check=False)
    return p.returncode, json.loads(p.stdout) if p.stdout.strip() else None


class Script:
    """A launch script started as a user would from the repo root, in its own session (so that a
    Ctrl-C can be sent to its whole process group as a terminal does)."""

    def __init__(self, name, *ros_args, env=None, cwd=ROOT):
        self.marker = "ut" + uuid.uuid4().hex[:10]   # the node name: in every command line and file name
        self.recordings = Path(cwd) / "recordings"   # where the node's default recordings go: the caller's folder
        self.before = set(self.recordings.glob("*.mcap")) if self.recordings.exists() else set()
        self.log = open(Path(os.environ.get("TMPDIR", "/tmp")) / f"{self.marker}.log", "w+")
        self.proc = subprocess.Popen(["bash", str(ROOT / "launch_scripts" / name), "-r", f"__node:={self.marker}",
                                      *ros_args],
                                     cwd=cwd, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True,
                                     env={**os.environ, "HALF_CAR_NETNS_NAME": self.marker, **(env or {})})

    def files(self):
        now = set(self.recordings.glob(f"*{self.marker}*.mcap")) if self.recordings.exists() else set()
        return sorted(now - self.before)

    def output(self):
        self.log.seek(0)
        return self.log.read()

    def progress(self):
        """What a working script grows: its output, and its recordings (the first build too)."""
        return os.path.getsize(self.log.name), sum(f.stat().st_size for f in self.files())

    def wait_recording(self, n_files, min_bytes=1):
        """Until `n_files` recordings of this script exist and each holds at least `min_bytes`;
        fails when the script ended, or when neither its output nor its files grew for STALL_S."""
        def there():
            fs = self.files()
            return len(fs) >= n_files and all(f.stat().st_size >= min_bytes for f in fs)
        ok = wait_until(there, self.progress, lambda: self.proc.poll() is not None)
        assert self.proc.poll() is None, f"script ended early:\n{self.output()}"
        assert ok, f"{n_files} recordings did not appear:\n{self.output()}"
        return self.files()

    def stop(self, how):
        if how == "sigterm":
            self.proc.send_signal(signal.SIGTERM)
        else:   # Ctrl-C in a terminal: SIGINT to every process of the foreground group
            os.killpg(self.proc.pid, signal.SIGINT)
        try:
            return wait_exit(self.proc, lambda: log_progress(self.output(), running=False))
        except AssertionError:
            os.killpg(self.proc.pid, signal.SIGKILL)
            raise AssertionError(f"the script stopped making progress after {how}:\n{self.output()}")

    def cleanup(self):
        for p, _ in processes_with(self.marker):
            try:
                os.kill(p, signal.SIGKILL)
            except OSError:
                pass
        for f in self.files():
            f.unlink()
        self.log.close()


@pytest.fixture
def script():
    made = []

    def start(*a, **kw):
        s = Script(*a, **kw)
        made.append(s)
        return s

    yield start
    for s in made:
        s.cleanup()


def assert_whole_recording(path, namespace, node):
    """A finished (summary, indexes), CRC-valid file, read back by the project's reader and by the
    mcap library, holding the node's own topics and no one else's."""
    rc, info = record_info(path)
    assert rc == 0 and info["complete"] and info["crc_checked"] and info["stopped_at"] is None, (path, rc, info)
    prefix = f"{namespace}/{node}/"
    states = [d for topic, _, _, d in mcap_messages(path) if topic == prefix + "state"]
    assert len(states) > 10, (path, len(states))
    own = {t["topic"] for t in info["topics"] if t["count"] > 0}
    assert prefix + "state" in own and prefix + "metrics" in own, own
    shared = ("/parameter_events", "/rosout", "/diagnostics", "/clock", "/tf", "/tf_static", f"{namespace}/robot_description")
    assert all(t.startswith(prefix) or t in shared for t in own), own
    return info


@pytest.mark.parametrize("how", ["sigterm", "ctrl-c"])
def test_fleet_writes_three_whole_distinct_files_and_leaves_nothing(script, how):
    s = script("fleet.sh", "-p", "publish_rate_hz:=200.0")
    files = s.wait_recording(3, min_bytes=200_000)
    time.sleep(1.0)
    rc = s.stop(how)
    assert rc == 0, s.output()
    assert processes_with(s.marker) == [], processes_with(s.marker)
    files = s.files()
    assert len(files) == 3 and len({f.name for f in files}) == 3, files
    for i in (1, 2, 3):
        (mine,) = [f for f in files if f.name.startswith(f"car{i}_")]
        assert_whole_recording(mine, f"/car{i}", s.marker)


@pytest.mark.parametrize("name,how", [("plant.sh", "sigterm"), ("plant.sh", "ctrl-c"),
                                      ("closed_loop.sh", "sigterm"), ("closed_loop.sh", "ctrl-c")])
def test_a_stopped_launch_script_leaves_no_process_and_a_whole_file(script, name, how):
    s = script(name)
    (f,) = s.wait_recording(1, min_bytes=100_000)
    rc = s.stop(how)
    assert rc == 0, s.output()
    left = processes_with(s.marker)
    if name == "closed_loop.sh":
        # The controller's command line does not carry the plant's node name: look for it too.
        left += [p for p in processes_with("skyhook_controller") if s.marker in Path(f"/proc/{p[0]}/environ").read_text(errors="replace")]
    assert left == [], left
    assert_whole_recording(f, "", s.marker)


def test_host_network_script_stops_whole(script):
    # HALF_CAR_HOST_NETWORK=1 runs in the network it is given (here the test's private one): its
    # own process group instead of a namespace, same promise.
    s = script("plant.sh", env={"HALF_CAR_HOST_NETWORK": "1"})
    (f,) = s.wait_recording(1, min_bytes=100_000)
    assert s.stop("sigterm") == 0, s.output()
    assert processes_with(s.marker) == []
    assert_whole_recording(f, "", s.marker)


def test_a_script_started_elsewhere_reads_and_writes_in_the_callers_folder(script, tmp_path):
    # The user's own parameter file, named relative to the folder they are in; /** so that it fits
    # the test's node name. The recording lands in that folder's recordings/, not the repo's.
    (tmp_path / "my.yaml").write_text("/**:\n  ros__parameters:\n    speed: 17.0\n    record:\n"
                                      "      path: mine.mcap\n")
    s = script("plant.sh", "--params-file", "my.yaml", cwd=tmp_path)
    assert wait_until(lambda: (tmp_path / "mine.mcap").exists() and (tmp_path / "mine.mcap").stat().st_size > 50_000,
                      s.progress, lambda: s.proc.poll() is not None), s.output()
    assert s.stop("sigterm") == 0, s.output()
    assert not (ROOT / "mine.mcap").exists()
    assert_whole_recording(tmp_path / "mine.mcap", "", s.marker)


def test_a_ros_cli_started_later_attaches_to_the_scripts_namespace(script):
    s = script("plant.sh")
    s.wait_recording(1, min_bytes=50_000)
    attach = f"{ROOT}/launch_scripts/attach.sh {s.marker} ros2 node list"
    assert attach in s.output(), s.output()
    # From the test's namespace the plant is out of sight; through the door it is on the graph.
    probe = ("import rclpy, time\n"
             "rclpy.init(); n = rclpy.create_node('attach_probe'); seen = set(); t0 = time.time()\n"
             f"while '{s.marker}' not in seen and time.time() - t0 < {STALL_S}:\n"
             "    rclpy.spin_once(n, timeout_sec=0.1); seen = {x for x, _ in n.get_node_names_and_namespaces()}\n"
             "print(sorted(seen))\n")
    p = subprocess.run(["bash", str(ROOT / "launch_scripts" / "attach.sh"), s.marker, sys.executable, "-c", probe],
                       capture_output=True, text=True, timeout=STALL_S + 30)
    assert p.returncode == 0 and s.marker in p.stdout, (p.stdout, p.stderr)
    listed = subprocess.run(["bash", str(ROOT / "launch_scripts" / "attach.sh"), "--list"], capture_output=True,
                            text=True, timeout=STALL_S)
    assert s.marker in listed.stdout.split(), listed.stdout
    assert s.stop("sigterm") == 0, s.output()
    # The door closes with the namespace; a late attach says so.
    gone = subprocess.run(["bash", str(ROOT / "launch_scripts" / "attach.sh"), s.marker, "true"], capture_output=True,
                          text=True, timeout=STALL_S)
    assert gone.returncode == 2 and f"namespace '{s.marker}' is not open" in gone.stderr, gone.stderr


def test_a_door_left_behind_or_taken_leads_nowhere(tmp_path):
    env = {**os.environ, "XDG_RUNTIME_DIR": str(tmp_path)}
    doors = tmp_path / "half_car" / "netns"
    attach = lambda *a: subprocess.run(["bash", str(ROOT / "launch_scripts" / "attach.sh"), *a], capture_output=True,
                                       text=True, timeout=STALL_S, env=env)
    first = subprocess.Popen(["bash", str(ROOT / "tests" / "netns.sh"), "sleep", "60"], env={**env, "HALF_CAR_NETNS_NAME": "dup"})
    try:
        assert wait_until(lambda: (doors / "dup").exists(), give_up=lambda: first.poll() is not None), "no door"
        # A second namespace of the same name is refused (it would take the first one's door).
        second = subprocess.run(["bash", str(ROOT / "tests" / "netns.sh"), "true"], capture_output=True, text=True,
                                timeout=STALL_S, env={**env, "HALF_CAR_NETNS_NAME": "dup"})
        assert second.returncode == 2 and "is open already" in second.stderr, second.stderr
        assert attach("dup", "true").returncode == 0
    finally:
        first.terminate()
        first.wait(timeout=STALL_S)
    # Doors left behind (a SIGKILL): one naming a live process of this very namespace (a PID
    # reused), one in the old one-PID form. Neither is entered, nor listed.
    me = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19]
    (doors / "reused").write_text(f"{os.getpid()} {me} {os.readlink('/proc/self/ns/net')}\n")
    (doors / "old").write_text(f"{os.getpid()}\n")
    for name in ["reused", "old"]:
        r = attach(name, "true")
        assert r.returncode == 2 and f"namespace '{name}' is not open" in r.stderr, (name, r.stderr)
    assert attach("--list").stdout.split() == []
    r = attach("true")   # no name: the only "open" ones are stale, so none is chosen
    assert r.returncode == 2 and "no launch script's namespace is open" in r.stderr, r.stderr
    # A doors folder others may write to is refused, not trusted.
    (tmp_path / "shared").mkdir(mode=0o777)
    os.chmod(tmp_path / "shared", 0o777)
    r = subprocess.run(["bash", str(ROOT / "tests" / "netns.sh"), "true"], capture_output=True, text=True,
                       timeout=STALL_S, env={**env, "XDG_RUNTIME_DIR": str(tmp_path / "shared"), "HALF_CAR_NETNS_NAME": "x"})
    assert r.returncode == 0, r.stderr   # its own half_car/ folder inside is made ours alone
    os.chmod(tmp_path / "shared" / "half_car" / "netns", 0o777)
    r = subprocess.run(["bash", str(ROOT / "tests" / "netns.sh"), "true"], capture_output=True, text=True,
                       timeout=STALL_S, env={**env, "XDG_RUNTIME_DIR": str(tmp_path / "shared"), "HALF_CAR_NETNS_NAME": "x"})
    assert r.returncode == 2 and "must be a folder of ours alone" in r.stderr, r.stderr


def test_sighup_finishes_the_recording_as_sigterm_does(ros, start_node, tmp_path):
    n = start_node()
    assert wait_until(lambda: (tmp_path / "node0.mcap").exists() and (tmp_path / "node0.mcap").stat().st_size > 20_000,
                      n.progress), n.log()
    n.proc.send_signal(signal.SIGHUP)
    assert n.wait(running=False) == 0, n.log()
    rc, info = record_info(tmp_path / "node0.mcap")
    assert rc == 0 and info["complete"] and info["crc_checked"], info


def clock_endpoints(ros, node_name):
    """(kind, type) of every /clock endpoint of node `node_name` (other nodes of earlier tests may
    linger in the graph until their lease ends: judge this node's own endpoints)."""
    pubs = [("publisher", i.topic_type) for i in ros.get_publishers_info_by_topic("/clock") if i.node_name == node_name]
    subs = [("subscription", i.topic_type) for i in ros.get_subscriptions_info_by_topic("/clock") if i.node_name == node_name]
    return sorted(pubs + subs)


def test_clock_has_one_type_and_only_in_sim_time(ros, start_node):
    wall = start_node("-r", "__node:=wall_plant", fqn="/wall_plant")
    assert spin_until(ros, lambda: "/wall_plant/state" in dict(ros.get_topic_names_and_types()))
    assert clock_endpoints(ros, "wall_plant") == []
    wall.terminate()
    start_node("-r", "__node:=sim_plant", "-p", "use_sim_time:=true", "-p", "real_time_factor:=1.0", fqn="/sim_plant")
    assert spin_until(ros, lambda: clock_endpoints(ros, "sim_plant") != [])
    spin_for(ros, 1.0)
    # One publisher, of the one type, and no subscription (ros2-client's spinner subscribed
    # /clock as builtin_interfaces/msg/Time).
    assert clock_endpoints(ros, "sim_plant") == [("publisher", "rosgraph_msgs/msg/Clock")]


def test_unstamped_road_samples_all_apply(road_topic_plant):
    # `ros2 topic pub /half_car/road half_car_msgs/msg/RoadProfile "{front: 0.02}"` sends stamp 0:
    # each such sample is taken at its arrival, not refused as older than the one before.
    plant = road_topic_plant()
    s, d = plant.states, plant.diagnostics
    heights = [0.01, 0.02, 0.03, 0.015, 0.0]
    for z in heights:
        plant.pub.publish(RoadProfile(front=z))   # header left default: stamp 0
        assert plant.shows(z), (z, s.msgs[-1].front_road_z)
    n = len(d.msgs)
    assert d.wait(n + 2)
    values = {kv.key: kv.value for st in d.msgs[-1].status for kv in st.values}
    refused = {k: v for k, v in values.items() if k.startswith("road_rejected") and v != "0"}
    assert refused == {}, refused


def test_a_second_node_on_one_record_path_refuses_and_the_first_file_survives(ros, start_node, tmp_path):
    path = tmp_path / "shared.mcap"
    first = start_node("-p", f"record.path:={path}")
    assert spin_until(ros, path.exists), "the first node made no recording"
    second = start_node("-r", "__node:=second", "-p", f"record.path:={path}", fqn="/second", wait=False)
    rc = second.wait(running=False)
    assert rc != 0, second.log()
    assert str(path) in second.log() and "exists" in second.log(), second.log()
    spin_for(ros, 1.0)
    assert first.terminate() == 0, first.log()
    assert_whole_recording(path, "", "half_car")


def test_real_time_factor_to_zero_at_run_time_records_every_message(ros, start_node, collect, tmp_path):
    # Sim time paced at 1x, then as fast as possible: every State of the run is in the file, one
    # per publication period without a gap, and the node reports no loss.
    path = tmp_path / "fast.mcap"
    n = start_node("-p", "use_sim_time:=true", "-p", "real_time_factor:=1.0", "-p", "publish_rate_hz:=100.0",
                   "-p", f"record.path:={path}")
    # Watched through /diagnostics only (1 Hz): a State reader would pace the fast run.
    d = collect(DiagnosticArray, "/diagnostics")
    sim_s = lambda: float(loop_status(d).get("sim_time_s", "0"))
    assert spin_until(ros, lambda: sim_s() >= 1.0, sim_s)
    p = Parameter(name="real_time_factor", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.0))
    (r,) = set_each(ros, p)
    assert r.successful, r.reason
    assert spin_until(ros, lambda: sim_s() >= 40.0, sim_s), "the fast run did not go on"
    assert n.terminate() == 0, n.log()
    log = n.log()
    assert "recorder lost" not in log and " 0 dropped" in log, log[-3000:]
    stamps = [d.header.stamp.sec * 10**9 + d.header.stamp.nanosec
              for topic, _, _, d in mcap_messages(path) if topic == "/half_car/state"]
    assert len(stamps) > 3000, len(stamps)   # well past the paced second: the fast part is there
    gaps = {b - a for a, b in zip(stamps, stamps[1:])}
    assert gaps == {10_000_000}, sorted(gaps)[:5]
