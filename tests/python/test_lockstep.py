"""Lockstep co-simulation (sync.mode lockstep) with a controller in rclpy, and the control services.

Truth: a second run (also with a busy loop on every core), and `half_car simulate --forces`,
the library driven offline by the forces the controller sent (no DDS, no scheduling).
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

from conftest import call, cpu_ticks, wait_exit
from _recording import half_car

PERIODS = 1000
PY = sys.executable
SKYHOOK = Path(__file__).with_name("_skyhook.py")
LOCKSTEP = ["-p", "sync.mode:=lockstep", "-p", "sync.period_s:=0.001", "-p", f"stop_after_s:={PERIODS * 0.001}"]
FIELDS = ["body_z", "body_pitch", "front_wheel_z", "rear_wheel_z", "front_node_z", "rear_node_z", "body_vz",
          "body_pitch_rate", "front_wheel_vz", "rear_wheel_vz", "front_node_vz", "rear_node_vz", "front_road_z",
          "rear_road_z", "front_actuator_force", "rear_actuator_force", "substeps"]


def summary_of(log):
    for line in log.splitlines():
        if line.startswith("half_car_node summary: "):
            return json.loads(line.split(": ", 1)[1])
    raise AssertionError("no summary in the node's log:\n" + log[-2000:])


def cpu_hogs():
    """A busy loop on every core (separate processes: no GIL between them)."""
    return [subprocess.Popen([PY, "-c", "while True: pass"]) for _ in range(os.cpu_count() or 1)]


def lockstep_run(start_node, tmp_path, name, hog=False):
    """A lockstep run of PERIODS periods against the sky-hook controller; its output and the node's summary."""
    node = start_node(*LOCKSTEP)
    hogs = cpu_hogs() if hog else []
    try:
        out = tmp_path / f"{name}.json"
        # The controller ends once it has every State; the node once its last period is done.
        # Both are waited for while the plant's simulated time moves (its status lines) or the
        # controller works (its CPU time: rclpy's start on a busy machine): a slow run is no
        # failure, a stuck one is.
        ctl_log = tmp_path / f"{name}_controller.log"
        with open(ctl_log, "w") as log:
            ctl = subprocess.Popen([PY, str(SKYHOOK), str(out), str(PERIODS)], stdout=log, stderr=subprocess.STDOUT)
            rc = wait_exit(ctl, lambda: (node.progress(), cpu_ticks(ctl.pid)))
        assert rc == 0, ctl_log.read_text()
        assert node.wait(stop_after_s=PERIODS * 0.001) == 0, node.log()
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    return json.loads(out.read_text()), summary_of(node.log()), node.log()


def row_of(m):
    """A State (JSON of `half_car simulate --forces`) as the controller keeps it."""
    return [m["header"]["stamp"]["sec"], m["header"]["stamp"]["nanosec"], m["absorber"]] + [m[f] for f in FIELDS]


def simulate_forces(tmp_path, forces, name):
    csv = tmp_path / f"{name}.csv"
    # repr() is the shortest decimal that reads back to the same double.
    csv.write_text("front,rear\n" + "".join(f"{f!r},{r!r}\n" for f, r in forces))
    p = half_car("simulate", "--forces", csv)
    return [row_of(json.loads(line)) for line in p.stdout.splitlines()]


def test_lockstep_runs_repeat_bit_for_bit_also_under_cpu_hogs_and_equal_simulate(ros, start_node, tmp_path):
    a, sa, log_a = lockstep_run(start_node, tmp_path, "a")
    b, sb, log_b = lockstep_run(start_node, tmp_path, "b", hog=True)
    for run, s, log in [(a, sa, log_a), (b, sb, log_b)]:
        # Every State once (State at t_0 .. t_PERIODS), stamps of consecutive periods: none lost.
        assert len(run["states"]) == PERIODS + 1
        assert [st[0] * 10**9 + st[1] for st in run["states"]] == [k * 1_000_000 for k in range(PERIODS + 1)]
        assert s["lockstep"]["periods"] == PERIODS and s["publish_errors"] == 0, s
        assert "0 dropped (queue full)" in log, log[-1500:]
        assert all(math.isfinite(x) for st in run["states"] for x in st[3:]), "a non-finite state"
    print(f"\nlockstep {PERIODS} periods: {a['periods_per_s']:.0f} periods/s, with hogs on {os.cpu_count()} cores "
          f"{b['periods_per_s']:.0f} periods/s; States sent again: {sa['lockstep']['resends']}, {sb['lockstep']['resends']}")
    # The plant moved (a test on rest would compare zeros): the road excites it.
    assert max(abs(st[3 + FIELDS.index("body_vz")]) for st in a["states"]) > 1e-3
    assert a["states"] == b["states"], "the run under CPU hogs differs"
    assert a["forces"] == b["forces"]
    # The library offline, driven by the same forces, gives the same States bit for bit.
    assert simulate_forces(tmp_path, a["forces"], "a") == a["states"]


def test_step_pause_resume_reset_answer_and_refuse_with_reasons(ros, start_node, tmp_path):
    from half_car_msgs.srv import Reset, Step
    from std_srvs.srv import Trigger
    start_node("-p", "sync.mode:=lockstep")

    def step(periods, front=(), rear=()):
        return call(ros, Step, "/half_car/step", Step.Request(periods=periods, front_force=list(front), rear_force=list(rear)))

    r = step(1)
    assert not r.success and "~/pause" in r.message, r.message  # running: pause first
    r = call(ros, Trigger, "/half_car/pause", Trigger.Request())
    assert r.success and "paused" in r.message, r.message
    for periods, front, rear, needle in [(0, (), (), "periods = 0"), (3, (1.0, 2.0), (1.0, 2.0), "2 entries for 3 periods"),
                                         (1, (1.0,), (), "the same number"), (1, (float("nan"),), (0.0,), "not a finite force"),
                                         (2_000_000, (), (), "at most")]:
        r = step(periods, front, rear)
        assert not r.success and needle in r.message, (periods, r.message)
    # Nothing moved by the refusals: a step of 5 periods with these forces is what the library
    # computes from t = 0 with them.
    forces = [(100.0, -50.0), (200.0, 0.0), (-300.0, 25.0), (0.0, 0.0), (50.5, 60.25)]
    r = step(5, [f for f, _ in forces], [b for _, b in forces])
    assert r.success, r.message
    want = simulate_forces(tmp_path, forces, "step")
    got = [r.state.header.stamp.sec, r.state.header.stamp.nanosec, r.state.absorber] + [getattr(r.state, f) for f in FIELDS]
    assert got == want[-1]
    # Held forces: the last one goes on.
    r = step(2)
    assert r.success and r.state.front_actuator_force == 50.5 and abs(r.state.header.stamp.nanosec - 7_000_000) < 2, r
    # Reset: a non-finite state is refused; from rest back to t = 0; from a given state.
    bad = Reset.Request(from_state=True)
    bad.state.body_vz = float("inf")
    r = call(ros, Reset, "/half_car/reset", bad)
    assert not r.success and "not finite" in r.message, r.message
    r = call(ros, Reset, "/half_car/reset", Reset.Request())
    assert r.success and r.state.header.stamp.sec == 0 and r.state.header.stamp.nanosec == 0, r
    assert all(getattr(r.state, f) == 0.0 for f in FIELDS[:12]), r.state
    given = Reset.Request(from_state=True)
    given.state.body_z, given.state.front_wheel_vz = 0.01, -0.2
    r = call(ros, Reset, "/half_car/reset", given)
    assert r.success and r.state.body_z == 0.01 and r.state.front_wheel_vz == -0.2, r
    r = call(ros, Trigger, "/half_car/resume", Trigger.Request())
    assert r.success and "running" in r.message, r.message
    r = call(ros, Trigger, "/half_car/resume", Trigger.Request())
    assert r.success and "already running" in r.message, r.message


def test_step_on_the_wall_clock_is_refused(ros, start_node):
    from half_car_msgs.srv import Step
    from std_srvs.srv import Trigger
    start_node()  # free running on the wall clock
    assert call(ros, Trigger, "/half_car/pause", Trigger.Request()).success
    r = call(ros, Step, "/half_car/step", Step.Request(periods=1))
    assert not r.success and "sim time" in r.message, r.message
