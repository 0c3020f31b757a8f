"""The launch files (launch/*.launch.py, plant.launch.xml) under the real Jazzy `ros2 launch`, from
the colcon install as a ROS user runs them: each starts what it says with the arguments given,
`--show-args` lists the arguments, the XML and Python plant launches start the same node with the
same parameters, and Ctrl-C leaves every recording finished and no process behind.

`ros2 launch` is not on the package registries: `HALF_CAR_ROS2_TOOLS=DIR bash tests/setup_env.sh`
installs it into the test venv from DIR (README, "Launch files"). Without it these tests skip,
saying so."""

import json
import os
import signal
import subprocess
import sys
import uuid
from pathlib import Path

import pytest

import conftest
from conftest import ROOT, STALL_S, call, node_names, spin_until, wait_exit, wait_until

ROS2 = Path(sys.executable).parent / "ros2"


def _has_launch():
    if not ROS2.exists():
        return False
    r = subprocess.run([sys.executable, "-c", "import launch_ros, ros2launch"], capture_output=True)
    return r.returncode == 0


pytestmark = pytest.mark.skipif(
    not _has_launch(),
    reason=f"the real `ros2 launch` is not installed in {Path(sys.executable).parent.parent}: "
           "HALF_CAR_ROS2_TOOLS=DIR bash tests/setup_env.sh installs it (README, 'Launch files')")

PLANT_ARGS = ["absorber", "speed", "road_source", "road_seed", "road_file", "use_sim_time", "real_time_factor",
              "record", "record_path", "stop_after_s", "namespace", "node_name", "params_file", "lockstep"]


def processes_with(marker):
    """Everything a launch started: its environment carries the marker."""
    return conftest.processes_with(marker, place="environ")


class Launch:
    """`ros2 launch half_car FILE ARGS...` started as a user does in a terminal: in its own session
    (a Ctrl-C reaches its whole process group), from `cwd`, in the sourced install's environment."""

    def __init__(self, sourced, cwd, file, *args):
        self.marker = "launch" + uuid.uuid4().hex[:10]
        self.log = open(Path(cwd) / f"{self.marker}.log", "w+")
        env = {**sourced, "HALF_CAR_TEST_MARKER": self.marker, "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen([str(ROS2), "launch", "half_car", file, *args], cwd=cwd, env=env,
                                     stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True)

    def output(self):
        self.log.seek(0)
        return self.log.read()

    def progress(self):
        return os.path.getsize(self.log.name)

    def ctrl_c(self):
        """SIGINT to the process group, as a terminal's Ctrl-C; the exit code once all ended."""
        os.killpg(self.proc.pid, signal.SIGINT)
        try:
            return wait_exit(self.proc, self.progress)
        except AssertionError:
            os.killpg(self.proc.pid, signal.SIGKILL)
            raise AssertionError(f"ros2 launch did not stop after Ctrl-C:\n{self.output()}")

    def kill(self):
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
        for pid, _ in processes_with(self.marker):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass


@pytest.fixture
def launch(sourced, tmp_path):
    made = []

    def start(file, *args, cwd=tmp_path):
        made.append(Launch(sourced, cwd, file, *args))
        return made[-1]

    yield start
    for lp in made:
        lp.kill()


def appears(ros, lp, *fqns):
    ok = spin_until(ros, lambda: set(fqns) <= node_names(ros) or lp.proc.poll() is not None, lp.progress)
    assert lp.proc.poll() is None, f"ros2 launch ended early:\n{lp.output()}"
    assert ok, f"{fqns} did not appear on the graph:\n{lp.output()}"


def parameters(ros, fqn):
    """Every parameter of node `fqn`, by name, as ros2 param dump reads them."""
    from rcl_interfaces.srv import GetParameters, ListParameters
    names = list(call(ros, ListParameters, f"{fqn}/list_parameters", ListParameters.Request()).result.names)
    values = call(ros, GetParameters, f"{fqn}/get_parameters", GetParameters.Request(names=names)).values
    return {n: {1: v.bool_value, 2: v.integer_value, 3: v.double_value, 4: v.string_value}.get(v.type)
            for n, v in zip(names, values)}


def record_info(path):
    p = subprocess.run([str(ROOT / "target/release/half_car"), "record-info", "--json", str(path)],
                       capture_output=True, text=True, timeout=STALL_S)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def assert_whole(path, topic):
    info = record_info(path)
    assert info["complete"] and info["crc_checked"] and info["stopped_at"] is None, (path, info)
    counts = {t["topic"]: t["count"] for t in info["topics"]}
    assert counts.get(topic, 0) > 10, (path, counts)
    return info


@pytest.mark.parametrize("file", ["plant.launch.py", "plant.launch.xml", "closed_loop.launch.py", "fleet.launch.py"])
def test_show_args_lists_every_argument(sourced, tmp_path, file):
    r = subprocess.run([str(ROS2), "launch", "half_car", file, "--show-args"], cwd=tmp_path, env=sourced,
                       capture_output=True, text=True, timeout=STALL_S)
    assert r.returncode == 0, r.stdout + r.stderr
    shown = {line.strip().strip("'").split("'")[0] for line in r.stdout.splitlines() if line.startswith("    '")}
    want = {"plant.launch.py": set(PLANT_ARGS), "plant.launch.xml": set(PLANT_ARGS),
            "closed_loop.launch.py": set(PLANT_ARGS) | {"c_sky", "max_force"},
            "fleet.launch.py": set(PLANT_ARGS) - {"namespace", "node_name", "road_seed", "record_path", "lockstep"}
            | {"count"}}[file]
    assert shown == want, (sorted(shown ^ want), r.stdout)
    # Every argument says what it is.
    assert r.stdout.count("(no default)") == 0 and r.stdout.count("no description") == 0, r.stdout


@pytest.mark.parametrize("file", ["plant.launch.py", "plant.launch.xml"])
def test_plant_launch_sets_what_it_is_given_and_ctrl_c_finishes_the_recording(ros, launch, tmp_path, file):
    # A relative params file, read from the folder ros2 launch runs in; an argument wins over it.
    (tmp_path / "mine.yaml").write_text("/**:\n  ros__parameters:\n    road:\n      seed: 9\n"
                                        "    speed: 11.0\n    rms_window_s: 3.0\n")
    lp = launch(file, "namespace:=car7", "absorber:=ines", "speed:=25.0", "params_file:=mine.yaml",
                "use_sim_time:=true", "record_path:=run.mcap")
    appears(ros, lp, "/car7/half_car")
    got = parameters(ros, "/car7/half_car")
    assert {k: got[k] for k in ["absorber", "speed", "road.seed", "rms_window_s", "use_sim_time", "record.path"]} == {
        "absorber": "ines", "speed": 25.0, "road.seed": 9, "rms_window_s": 3.0, "use_sim_time": True,
        "record.path": "run.mcap"}, got
    from half_car_msgs.msg import State
    from conftest import Collector
    c = Collector(ros, State, "/car7/half_car/state")
    assert c.wait(20), f"no State:\n{lp.output()}"
    c.close()
    assert lp.ctrl_c() == 0, lp.output()
    assert processes_with(lp.marker) == [], processes_with(lp.marker)
    assert_whole(tmp_path / "run.mcap", "/car7/half_car/state")


def test_xml_and_python_plant_launches_start_the_same_node_with_the_same_parameters(ros, launch, tmp_path):
    args = ["absorber:=original", "speed:=12.5", "road_source:=harmonic", "road_seed:=4", "record:=false",
            "real_time_factor:=2.0", "use_sim_time:=true", "stop_after_s:=600.0", "node_name:=twin"]
    seen = {}
    for file in ["plant.launch.py", "plant.launch.xml"]:
        lp = launch(file, *args)
        appears(ros, lp, "/twin")
        seen[file] = parameters(ros, "/twin")
        assert lp.ctrl_c() == 0, lp.output()
        wait_until(lambda: "/twin" not in node_names(ros))
    py, xml = seen.values()
    assert py == xml, {k: (py.get(k), xml.get(k)) for k in set(py) | set(xml) if py.get(k) != xml.get(k)}
    assert (py["absorber"], py["speed"], py["road.source"], py["record.enabled"]) == ("original", 12.5, "harmonic", False)


def test_closed_loop_launch_runs_the_controller_in_lockstep(ros, launch, tmp_path):
    from half_car_msgs.msg import State
    from conftest import Collector
    lp = launch("closed_loop.launch.py", "lockstep:=true", "namespace:=cl", "c_sky:=3000.0", "max_force:=400.0",
                "record_path:=loop.mcap")
    appears(ros, lp, "/cl/half_car", "/cl/skyhook_controller")
    got = parameters(ros, "/cl/half_car")
    assert (got["sync.mode"], got["use_sim_time"]) == ("lockstep", True), got
    c = Collector(ros, State, "/cl/half_car/state", depth=1000)
    # In lockstep every period waits for the controller: the plant advancing is the loop closing.
    assert spin_until(ros, lambda: len(c.msgs) > 200 and any(m.front_actuator_force != 0.0 for m in c.msgs),
                      lambda: len(c.msgs), lambda: len(c.msgs) > 20000), f"no force in the loop:\n{lp.output()}"
    forces = [f for m in c.msgs for f in (m.front_actuator_force, m.rear_actuator_force)]
    assert max(abs(f) for f in forces) <= 400.0 + 1e-9, max(abs(f) for f in forces)
    c.close()
    assert lp.ctrl_c() == 0, lp.output()
    assert processes_with(lp.marker) == [], processes_with(lp.marker)
    assert_whole(tmp_path / "loop.mcap", "/cl/half_car/actuator_force")


def test_fleet_launch_starts_its_plants_each_on_its_road_and_recording(ros, launch, tmp_path):
    # Per-plant arguments given on the command line do not reach the plants.
    lp = launch("fleet.launch.py", "count:=2", "absorber:=ines", "speed:=18.0", "node_name:=foo", "lockstep:=true")
    appears(ros, lp, "/car1/half_car", "/car2/half_car")
    for i in (1, 2):
        got = parameters(ros, f"/car{i}/half_car")
        assert (got["road.seed"], got["absorber"], got["speed"]) == (i, "ines", 18.0), got
    rec = tmp_path / "recordings"
    assert wait_until(lambda: len(list(rec.glob("car*_half_car_*.mcap"))) == 2, lp.progress), lp.output()
    from half_car_msgs.msg import State
    from conftest import Collector
    c = Collector(ros, State, "/car2/half_car/state")
    assert c.wait(20), lp.output()
    c.close()
    assert lp.ctrl_c() == 0, lp.output()
    assert processes_with(lp.marker) == [], processes_with(lp.marker)
    for i in (1, 2):
        (f,) = rec.glob(f"car{i}_half_car_*.mcap")
        assert_whole(f, f"/car{i}/half_car/state")


def test_closed_loop_ends_when_its_controller_cannot_start(launch):
    # An integer gain (a double is asked for): the controller refuses and exits; the launch must
    # not leave the plant running open loop.
    lp = launch("closed_loop.launch.py", "c_sky:=4000", "record:=false")
    assert wait_exit(lp.proc, lp.progress) == 0, lp.output()
    out = lp.output()
    assert "write 4000.0" in out and "sending signal 'SIGINT' to process[half_car_node" in out, out
    assert processes_with(lp.marker) == [], processes_with(lp.marker)


@pytest.mark.parametrize("count", ["0", "many", "101"])
def test_fleet_refuses_a_count_it_cannot_start(sourced, tmp_path, count):
    r = subprocess.run([str(ROS2), "launch", "half_car", "fleet.launch.py", f"count:={count}"], cwd=tmp_path,
                       env=sourced, capture_output=True, text=True, timeout=STALL_S)
    assert r.returncode != 0 and f"count:={count}: give a whole number of plants from 1 to 100" in r.stdout + r.stderr, \
        r.stdout + r.stderr
