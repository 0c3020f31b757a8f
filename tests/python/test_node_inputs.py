"""Inputs: a road published on the topic drives the plant; actuator force moves the body and
times out; bad road samples are refused and counted."""

import math

from conftest import STALL_S, header, publish_until, reliable, spin_until, stamp_s
from half_car_msgs.msg import State, ActuatorForce, Metrics
from test_node_params import get


def test_road_on_topic_drives_the_plant(road_topic_plant):
    plant = road_topic_plant()
    s = plant.states
    # A 5 cm step under both wheels (rear given), held for 4 simulated seconds: 400 States at
    # 100 Hz (counted, not read off the stamps: in wall-clock mode a stall of the node moves its
    # stamps on, not its simulated time). Static truth: the whole car rises 5 cm (all springs
    # back at their static length).
    sent = [0]

    def sample():
        sent[0] += 1
        return plant.sample(0.05, 0.05)

    def settled():
        return sum(m.front_road_z == 0.05 for m in s.msgs) >= 400
    assert publish_until(plant.probe, plant.pub, sample, settled, lambda: len(s.msgs), lambda: len(s.msgs) > 2000), \
        "the road step was not held for 4 simulated s within 2000 States"
    last = s.msgs[-1]
    assert last.front_road_z == 0.05 and last.rear_road_z == 0.05
    assert abs(last.body_z - 0.05) < 2e-3 and abs(last.front_wheel_z - 0.05) < 2e-3, (last.body_z, last.front_wheel_z)
    # Bad samples: NaN, a stamp before the newest sample, one older than road.max_age_s
    # (1 s) and one further ahead than road.max_lead_s are refused and counted by kind.
    plant.publish(math.nan, 0.0)
    for shift in (-0.5, -10.0, 3600.0):
        plant.publish(0.07, 0.07, shift_s=shift)
    kinds = ("road_rejected_nonfinite", "road_rejected_out_of_order", "road_rejected_stale", "road_rejected_future")
    assert [plant.counted(k, 1) for k in kinds] == [1, 1, 1, 1], plant.status()
    assert s.msgs[-1].front_road_z == 0.05
    # Samples are taken when they arrive: one that comes while the loop waits for a deadline
    # runs that step at once. (How many of them find it waiting depends on the machine's load:
    # most on a quiet machine; the bar is that they are taken early at all, and no more than sent.)
    early = int(plant.status()["early_steps_on_input"])
    assert 0 < early <= sent[0] + 4, (early, sent[0])


def test_actuator_force_moves_body_and_times_out(ros, start_node, collect):
    # Flat road, original suspension: a constant force F between body and wheel at both axles.
    # Static truth: forces and moments on the body balance only if each suspension spring
    # carries F, so the deflection is F/k per axle and the wheels stay put.
    # The timeout (0.5 s) is far above the 20 ms between commands, so that a probe slowed by a busy
    # machine still holds the force.
    start_node("--params-file", "params/original.yaml", "-p", "road.source:=harmonic", "-p", "road.amplitude:=0.0",
               "-p", "actuator_timeout_s:=0.5")
    k = get(ros, "front.k", "rear.k")
    pub = ros.create_publisher(ActuatorForce, "/half_car/actuator_force", reliable())
    s = collect(State, "/half_car/state", depth=1000)
    m = collect(Metrics, "/half_car/metrics", depth=1000)
    from diagnostic_msgs.msg import DiagnosticArray
    from conftest import counted, loop_values
    diag = collect(DiagnosticArray, "/diagnostics")
    try:
        assert spin_until(ros, lambda: pub.get_subscription_count() > 0)
        f = 900.0
        sent = []

        def command():
            sent.append(ActuatorForce(header=header(ros), front=f, rear=f))
            return sent[-1]

        def held_s():
            """Simulated time over which the newest States have all carried the force (counted
            at 100 Hz: in wall-clock mode a stall moves the stamps on, not the plant)."""
            run = 0
            for x in reversed(s.msgs):
                if x.front_actuator_force != f:
                    break
                run += 1
            return run * 0.01
        # Held for 4 simulated seconds: the body mode (about 1.3 Hz, damping ratio about 0.2) has settled.
        assert publish_until(ros, pub, command, lambda: held_s() >= 4.0, lambda: len(s.msgs), lambda: len(s.msgs) > 2000), \
            "the force was not held for 4 simulated s within 2000 States"
        last = s.msgs[-1]
        assert last.front_actuator_force == f and last.rear_actuator_force == f
        # The Metrics of the same instant (both go out at every publish_rate_hz instant).
        at = lambda: [x for x in m.msgs if x.header.stamp == last.header.stamp]
        assert spin_until(ros, at, lambda: len(m.msgs),
                          lambda: m.msgs and stamp_s(m.msgs[-1].header.stamp) > stamp_s(last.header.stamp)), \
            "no Metrics at the State's stamp"
        mm = at()[0]
        for axle, defl in (("front", mm.front_suspension_deflection), ("rear", mm.rear_suspension_deflection)):
            want = f / k[f"{axle}.k"]
            assert abs(defl - want) < 0.02 * want, (axle, defl, want)
        assert last.body_z > 0.0 and abs(last.front_wheel_z) < 1e-3
        # No more commands: zero after actuator_timeout_s, not before it (stamps and the node's
        # clock are both the system clock here: wall-clock mode).
        t_sent = stamp_s(sent[-1].header.stamp)
        assert spin_until(ros, lambda: s.msgs[-1].front_actuator_force == 0.0, lambda: len(s.msgs),
                          lambda: stamp_s(s.msgs[-1].header.stamp) > t_sent + 5.0), "the force did not time out"
        zero = next(x for x in s.msgs if x.front_actuator_force == 0.0 and stamp_s(x.header.stamp) > t_sent)
        assert stamp_s(zero.header.stamp) - t_sent >= 0.5 - 0.011, stamp_s(zero.header.stamp) - t_sent
        # The timeout is said: counted once (one silence, not once per step), WARN.
        assert counted(ros, diag, "actuator_timed_out", 1) == 1
        first = next(a for a in diag.msgs if int(loop_values(a).get("actuator_timed_out", "0")) > 0)
        assert first.status[0].level in (1, b"\x01"), (first.status[0].level, first.status[0].message)
    finally:
        ros.destroy_publisher(pub)


def test_skyhook_controller_closes_the_loop(ros, start_node, collect):
    import subprocess
    import signal as sig
    from conftest import NODE_BIN
    start_node("-p", "publish_rate_hz:=200.0")
    ctrl = subprocess.Popen([str(NODE_BIN.parent / "skyhook_controller"), "--ros-args", "-p", "c_sky:=2000.0",
                             "-p", "max_force:=500.0"], stderr=subprocess.PIPE, text=True)
    s = collect(State, "/half_car/state", depth=1000)
    try:
        assert spin_until(ros, lambda: len(s.msgs) > 50 and s.msgs[-1].front_actuator_force != 0.0, lambda: len(s.msgs),
                          lambda: len(s.msgs) > 3000), "no force applied within 3000 States"
        n0 = len(s.msgs)
        assert s.wait(n0 + 200), "the States stopped"   # 1 simulated s at 200 Hz
        recent = s.msgs[n0:]
        forces = [m.front_actuator_force for m in recent] + [m.rear_actuator_force for m in recent]
        # Bounded by max_force; nonzero; the sky-hook opposes the body's vertical motion: the sum
        # of both axles' forces is -c_sky (v_front + v_rear) = -c_sky (2 zs' + (lr - lf) phi'), the
        # pitch term being small (lr - lf = 0.2 m), and it acts one controller round trip late.
        assert all(abs(f) <= 500.0 for f in forces) and any(f != 0.0 for f in forces)
        opposed = sum(1 for m in recent if (m.front_actuator_force + m.rear_actuator_force) * m.body_vz <= 0)
        assert opposed > 0.6 * len(recent), (opposed, len(recent))
    finally:
        ctrl.send_signal(sig.SIGTERM)
        assert ctrl.wait(timeout=STALL_S) == 0, ctrl.stderr.read()


def test_road_file_switch_at_run_time(ros, start_node, collect, tmp_path):
    from test_node_params import set_atomic, strp, get
    # road.file may name only files under files.roots (read-only): let it read this test's folder.
    start_node("-p", "road.source:=harmonic", "-p", "road.amplitude:=0.0", "-p", f"files.roots:={tmp_path}")
    s = collect(State, "/half_car/state", depth=1000)
    # A missing file is refused with the reason and nothing changes.
    r = set_atomic(ros, strp("road.source", "file"), strp("road.file", str(tmp_path / "nope.csv")))
    assert not r.successful and "nope.csv" in r.reason, r.reason
    assert get(ros, "road.source")["road.source"] == "harmonic"
    csv = tmp_path / "road.csv"
    csv.write_text("t,zf,zr\n0.0,0.03,0.03\n100000.0,0.03,0.03\n")
    r = set_atomic(ros, strp("road.source", "file"), strp("road.file", str(csv)))
    assert r.successful, r.reason
    # Static truth again: a constant 3 cm under both wheels lifts the whole car by 3 cm, once
    # 3 simulated seconds have let the body mode settle.
    n0 = len(s.msgs)
    assert spin_until(ros, lambda: s.msgs and s.msgs[-1].front_road_z == 0.03, lambda: len(s.msgs),
                      lambda: len(s.msgs) > n0 + 1000), "the file's road did not apply within 1000 States"
    assert s.wait(len(s.msgs) + 300), "the States stopped"   # 3 simulated s at 100 Hz
    assert abs(s.msgs[-1].body_z - 0.03) < 1.5e-3, s.msgs[-1].body_z
