"""Parameters as `ros2 param` sees them: list, describe with ranges, get, set (atomic and not),
refusals with the reason and no change, /parameter_events."""

import math

from conftest import call, spin_until, stamp_s
from half_car_msgs.msg import Metrics
from rcl_interfaces.msg import Parameter, ParameterValue, ParameterType, ParameterEvent
from rcl_interfaces.srv import (DescribeParameters, GetParameters, GetParameterTypes, ListParameters,
                                SetParameters, SetParametersAtomically)

N = "/half_car"
SOME_NAMES = ["absorber", "front.b", "front.kb", "front.cb", "rear.b", "rear.kb", "rear.cb", "speed", "road.source",
              "road.gq_n0", "road.seed", "road.amplitude", "road.frequency", "road.file", "rms_window_s", "rate_hz",
              "publish_rate_hz", "vehicle.ms", "front.k", "record.enabled", "record.path", "use_sim_time", "real_time_factor"]


def dbl(name, x):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=x))


def intp(name, x):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=x))


def strp(name, x):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=x))


def get(ros, *names):
    r = call(ros, GetParameters, f"{N}/get_parameters", GetParameters.Request(names=list(names)))
    out = {}
    for n, v in zip(names, r.values):
        out[n] = {1: v.bool_value, 2: v.integer_value, 3: v.double_value, 4: v.string_value}.get(v.type)
    return out


def set_each(ros, *params):
    return call(ros, SetParameters, f"{N}/set_parameters", SetParameters.Request(parameters=list(params))).results


def set_atomic(ros, *params):
    return call(ros, SetParametersAtomically, f"{N}/set_parameters_atomically",
                SetParametersAtomically.Request(parameters=list(params))).result


def test_list_describe_and_types(ros, start_node):
    start_node()
    names = call(ros, ListParameters, f"{N}/list_parameters", ListParameters.Request()).result.names
    for n in SOME_NAMES:
        assert n in names, n
    d = call(ros, DescribeParameters, f"{N}/describe_parameters", DescribeParameters.Request(names=["front.b", "absorber", "vehicle.ms", "road.seed"])).descriptors
    b, absorber, ms, seed = d
    assert b.type == ParameterType.PARAMETER_DOUBLE and "inertance" in b.description
    assert len(b.floating_point_range) == 1
    r = b.floating_point_range[0]
    assert 0.0 <= r.from_value < 200.0 < r.to_value, r  # the default 200 kg lies inside
    assert "Range" in b.description and not b.read_only
    assert "ides" in absorber.additional_constraints and absorber.type == ParameterType.PARAMETER_STRING
    assert ms.read_only
    assert seed.type == ParameterType.PARAMETER_INTEGER and len(seed.integer_range) == 1
    types = call(ros, GetParameterTypes, f"{N}/get_parameter_types", GetParameterTypes.Request(names=["front.b", "road.seed", "nope"])).types
    assert list(types) == [ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_INTEGER, ParameterType.PARAMETER_NOT_SET]


def test_bad_sets_are_refused_with_reason_and_change_nothing(ros, start_node):
    start_node()
    before = get(ros, "front.b", "vehicle.ms", "absorber", "speed")
    cases = [
        (dbl("front.b", -1.0), "front.b"),
        (dbl("front.b", math.nan), "finite"),
        (intp("front.b", 150), "double"),
        (strp("front.b", "heavy"), "double"),
        (dbl("no.such.param", 1.0), "unknown parameter 'no.such.param'"),
        (dbl("vehicle.ms", 700.0), "read-only"),
        (strp("absorber", "magic"), "magic"),
    ]
    for p, needle in cases:
        (r,) = set_each(ros, p)
        assert not r.successful and needle in r.reason, (p.name, r.reason)
        ra = set_atomic(ros, p)
        assert not ra.successful and needle in ra.reason, (p.name, ra.reason)
    # Atomic: one bad value refuses the whole batch.
    ra = set_atomic(ros, dbl("speed", 20.0), dbl("front.b", -5.0))
    assert not ra.successful and "front.b" in ra.reason
    assert get(ros, "front.b", "vehicle.ms", "absorber", "speed") == before


def test_good_sets_apply_and_are_announced(ros, start_node, collect):
    start_node()
    ev = collect(ParameterEvent, "/parameter_events", depth=100)
    # The node's own writer (the probe, an rclpy node, has one of its own).
    assert spin_until(ros, lambda: any(i.node_name == "half_car" for i in ros.get_publishers_info_by_topic("/parameter_events"))), \
        "the node's /parameter_events writer never showed"
    # The graph shows the node's writer a moment before it has matched this reader (seen under
    # load: the first event went to nobody): set a new value until one is announced; each set
    # is checked, and the test fails only when 50 in a row go unannounced.
    announced = lambda: any(p.name == "front.b" for e in ev.msgs if e.node == N for p in e.changed_parameters)
    for i in range(50):
        b = 150.0 + i
        (r,) = set_each(ros, dbl("front.b", b))
        assert r.successful, r.reason
        if spin_until(ros, announced, stall_s=1.0):
            break
    assert announced(), "no change of front.b was announced on /parameter_events"
    assert get(ros, "front.b")["front.b"] == b
    # Switching the absorber alone resets kb/cb to the new kind's defaults: announced too.
    ra = set_atomic(ros, strp("absorber", "ines"))
    assert ra.successful, ra.reason
    spin_until(ros, lambda: any(any(p.name == "rear.cb" for p in e.changed_parameters) for e in ev.msgs))
    changed = {p.name for e in ev.msgs if e.node == N for p in e.changed_parameters}
    assert {"front.b", "absorber", "front.kb", "front.cb", "rear.kb", "rear.cb"} <= changed, changed
    m = collect(Metrics, "/half_car/metrics")
    assert m.wait(5) and m.msgs[-1].absorber == "ines"


def test_parameter_change_moves_dynamics_in_expected_direction(ros, start_node, collect):
    # The original suspension is linear: doubling the harmonic road amplitude doubles the
    # steady-state body acceleration (independent truth: linearity). Sim time at 10x, 2 s window.
    start_node("--params-file", "params/original.yaml", "-p", "road.source:=harmonic", "-p", "road.amplitude:=0.01",
               "-p", "road.frequency:=1.5", "-p", "rms_window_s:=2.0", "-p", "use_sim_time:=true", "-p", "real_time_factor:=10.0")
    m = collect(Metrics, "/half_car/metrics", depth=1000)
    ev = collect(ParameterEvent, "/parameter_events", depth=100)

    def rms_at_sim(t_min):
        assert spin_until(ros, lambda: m.msgs and stamp_s(m.msgs[-1].header.stamp) >= t_min, lambda: len(m.msgs)), \
            "sim time did not advance"
        return m.msgs[-1].body_vertical_accel_rms

    a1 = rms_at_sim(10.0)
    assert a1 > 0.0
    (r,) = set_each(ros, dbl("road.amplitude", 0.02))
    assert r.successful, r.reason
    # When it applied, in the node's time: the stamp of its parameter event (sim time). The
    # service call itself may take a wall second (discovery) = 10 simulated seconds.
    assert spin_until(ros, lambda: any(p.name == "road.amplitude" for e in ev.msgs for p in e.changed_parameters))
    t_change = next(stamp_s(e.stamp) for e in ev.msgs if any(p.name == "road.amplitude" for p in e.changed_parameters))
    assert t_change > 10.0
    # Transient (body mode ~1.3 Hz, damping ratio ~0.2) decays within 3 s; then a 2 s window.
    a2 = rms_at_sim(t_change + 6.0)
    assert abs(a2 / a1 - 2.0) < 0.02, (a1, a2)
