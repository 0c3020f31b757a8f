"""The node on the graph: metrics and state at the configured rate with plausible values,
namespaces and remaps, sim time with /clock."""

from conftest import spin_for, stamp_s, node_names
from half_car_msgs.msg import Metrics, State
from rosgraph_msgs.msg import Clock
from diagnostic_msgs.msg import DiagnosticArray


def test_metrics_arrive_at_publish_rate_with_plausible_values(ros, start_node, collect):
    start_node("-p", "publish_rate_hz:=50.0")
    m = collect(Metrics, "/half_car/metrics", depth=500)
    assert m.wait(1, 10.0), "no metrics"
    m.msgs.clear(), m.times.clear()
    spin_for(ros, 3.0)
    n = len(m.msgs)
    # Configured rate, exactly: consecutive stamps 1/50 s apart, none missing (reliable).
    stamps = [stamp_s(x.header.stamp) for x in m.msgs]
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    assert all(abs(g - 0.02) < 1e-6 for g in gaps), sorted(gaps)[-3:]
    # And in wall time (wall-clock mode): 3 s of spinning gives about 150 (loose: scheduling).
    assert 100 <= n <= 200, n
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
    assert s.wait(20, 10.0) and d.wait(2, 10.0)
    st = s.msgs[-1]
    assert st.absorber == "ides" and st.substeps >= 1
    # IDES has absorber nodes: they move with the road excitation.
    assert st.front_node_z != 0.0 and st.front_road_z != 0.0
    status = d.msgs[-1].status[0]
    kv = {v.key: v.value for v in status.values}
    for key in ("lateness_p50_s", "lateness_p99_s", "overruns_total", "road_rejected_nonfinite", "integration_faults", "period_mean_s"):
        assert key in kv, key
    assert abs(float(kv["period_mean_s"]) - 1e-3) < 2e-4, kv["period_mean_s"]
    assert kv["integration_faults"] == "0"


def test_namespace_node_name_and_remap(ros, start_node, collect):
    start_node("-r", "__ns:=/car1", "-r", "__node:=plant", "-r", "~/metrics:=/fleet/car1_metrics",
               fqn="/car1/plant")
    assert "/car1/plant" in node_names(ros)
    m = collect(Metrics, "/fleet/car1_metrics")
    s = collect(State, "/car1/plant/state")
    assert m.wait(3, 10.0) and s.wait(3, 10.0)


def test_sim_time_publishes_clock(ros, start_node, collect):
    start_node("-p", "sim_time:=true", "-p", "real_time_factor:=5.0", "-p", "publish_rate_hz:=100.0")
    c = collect(Clock, "/clock", depth=1000)
    m = collect(Metrics, "/half_car/metrics", depth=1000)
    assert c.wait(50, 10.0) and m.wait(50, 10.0)
    clocks = [stamp_s(x.clock) for x in c.msgs]
    # Sim time starts at 0 and advances by 1/publish_rate per message, like the metrics stamps.
    assert clocks[0] < 10.0 and all(abs((b - a) - 0.01) < 1e-6 for a, b in zip(clocks, clocks[1:]))
    assert stamp_s(m.msgs[0].header.stamp) < 10.0
    # Paced at 5x: simulated seconds per wall second (loose: wall-clock scheduling).
    rate = (clocks[-1] - clocks[0]) / (c.times[-1] - c.times[0])
    assert 3.0 < rate < 7.0, rate
