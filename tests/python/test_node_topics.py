"""The node on the graph: metrics and state at the configured rate with plausible values,
namespaces and remaps, sim time with /clock."""

from conftest import loop_values, node_names, skipped_s, spin_until, stamp_s, unexplained_gaps
from half_car_msgs.msg import Metrics, State
from rosgraph_msgs.msg import Clock
from diagnostic_msgs.msg import DiagnosticArray


def test_metrics_arrive_at_publish_rate_with_plausible_values(ros, start_node, collect):
    start_node("-p", "publish_rate_hz:=50.0")
    m = collect(Metrics, "/half_car/metrics", depth=500)
    d = collect(DiagnosticArray, "/diagnostics")
    assert m.wait(1) and d.wait(1), "no metrics or diagnostics"
    m.clear()
    skipped0 = skipped_s(d, -1)   # what the node had skipped before the window
    assert m.wait(150), "the metrics stopped"
    # Configured rate, exactly: consecutive stamps 1/50 s apart, none missing (reliable), but for
    # time the node counted as skipped meanwhile (a stall of over 0.1 s on a busy machine).
    assert d.wait(len(d.msgs) + 1)
    skipped = skipped_s(d, -1) - skipped0
    odd = unexplained_gaps([stamp_s(x.header.stamp) for x in m.msgs], 0.02, skipped)
    assert not odd, (odd, skipped)
    # And on the wall clock (wall-clock mode): stamps are the system clock's time of the step, so
    # none is ahead of when the probe received it (a plant running faster than the clock would
    # be; an early step on input is at most one 1 ms period ahead). How far behind depends on
    # the machine's load: that is the lateness in /diagnostics, not a bar here.
    ahead = [stamp_s(x.header.stamp) - t for x, t in zip(m.msgs, m.unix_times)]
    assert max(ahead) < 2e-3, max(ahead)
    last = m.msgs[-1]
    assert last.header.frame_id == "base_link" and last.absorber == "ides"
    # ISO 8608 road of the study at 15 m/s: body acceleration RMS of a few tenths of m/s^2
    # (the batch tool gives ~0.6 for the original suspension over 50 s).
    assert 0.05 < last.body_vertical_accel_rms < 3.0, last.body_vertical_accel_rms
    assert 0.0 < last.front_suspension_deflection_rms < 0.05
    assert 10.0 < last.front_dynamic_tire_load_rms < 5000.0
    assert 0.0 < last.rms_window <= 5.0 + 1e-9


def test_state_and_diagnostics(ros, start_node, collect):
    start_node()
    s = collect(State, "/half_car/state")
    d = collect(DiagnosticArray, "/diagnostics")
    assert s.wait(20) and d.wait(2)
    st = s.msgs[-1]
    assert st.absorber == "ides" and st.substeps >= 1
    # IDES has absorber nodes: they move with the road excitation.
    assert st.front_node_z != 0.0 and st.front_road_z != 0.0
    status = d.msgs[-1].status[0]
    kv = {v.key: v.value for v in status.values}
    for key in ("lateness_p50_s", "lateness_p99_s", "overruns_total", "road_rejected_nonfinite", "integration_faults", "period_mean_s"):
        assert key in kv, key
    # Deadlines are absolute (start + k/rate): ticks come no faster than 1 ms on average. (How much
    # slower depends on the machine's load: a late tick integrates every step that is due.)
    assert 0.95e-3 < float(kv["period_mean_s"]) < 0.1, kv["period_mean_s"]
    assert kv["integration_faults"] == "0"


def test_namespace_node_name_and_remap(ros, start_node, collect):
    start_node("-r", "__ns:=/car1", "-r", "__node:=plant", "-r", "~/metrics:=/fleet/car1_metrics",
               fqn="/car1/plant")
    assert "/car1/plant" in node_names(ros)
    m = collect(Metrics, "/fleet/car1_metrics")
    s = collect(State, "/car1/plant/state")
    assert m.wait(3) and s.wait(3)


def test_sim_time_publishes_clock(ros, start_node, collect):
    start_node("-p", "use_sim_time:=true", "-p", "real_time_factor:=5.0", "-p", "publish_rate_hz:=100.0")
    c = collect(Clock, "/clock", depth=1000)
    m = collect(Metrics, "/half_car/metrics", depth=1000)
    d = collect(DiagnosticArray, "/diagnostics")
    assert c.wait(500) and m.wait(50) and d.wait(5)
    clocks = [stamp_s(x.clock) for x in c.msgs]
    # Sim time starts at 0 and advances by 1/publish_rate per message, like the metrics stamps.
    assert clocks[0] < 10.0 and all(abs((b - a) - 0.01) < 1e-6 for a, b in zip(clocks, clocks[1:]))
    assert stamp_s(m.msgs[0].header.stamp) < 10.0
    # Paced at 5x, judged on the node's own /diagnostics (one a wall second) and the times it
    # wrote them (DDS source timestamps): simulated time, plus the steps it left out when a busy
    # machine held it back more than 0.1 s (skipped_steps, 1 ms each), per wall second. Within
    # a few catch-ups (0.1 simulated s each) over the 3 wall s between the second and the fifth.
    def paced_s(k):
        kv = loop_values(d.msgs[k])
        return float(kv["sim_time_s"]) + int(kv["skipped_steps"]) * 1e-3
    rate = (paced_s(4) - paced_s(1)) / ((d.sent_ns[4] - d.sent_ns[1]) * 1e-9)
    assert 4.75 < rate < 5.25, rate


def test_status_line_goes_to_rosout(ros, start_node, collect):
    from rcl_interfaces.msg import Log
    logs = collect(Log, "/rosout", depth=100)
    n = start_node()  # status_period_s 1.0 (conftest)
    assert spin_until(ros, lambda: any("real-time factor" in m.msg for m in logs.msgs), lambda: len(logs.msgs),
                      lambda: len(logs.msgs) > 50), \
        [m.msg for m in logs.msgs]
    line = next(m for m in logs.msgs if "real-time factor" in m.msg)
    assert line.name == "half_car" and "body accel RMS" in line.msg
    assert "real-time factor" in n.log()  # and on stderr
