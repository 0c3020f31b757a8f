"""The node's own recordings: in sim time as fast as possible they analyse to exactly what
`half_car simulate` gives for the same settings; a wall-clock run with a parameter change
ended by SIGTERM leaves a complete file that both readers decode, split at the change."""
import json

from conftest import call, loop_values, unexplained_gaps
from half_car_msgs.msg import State
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParametersAtomically

from _recording import half_car, mcap_messages, ns, rosbags_messages

RMS = ["bva_rms", "bpa_rms", "sdf_rms", "sdr_rms", "dtlf_rms", "dtlr_rms"]


def _set_front_b(ros, value):
    p = Parameter(name="front.b", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
    r = call(ros, SetParametersAtomically, "/half_car/set_parameters_atomically",
             SetParametersAtomically.Request(parameters=[p])).result
    assert r.successful, r.reason


def test_sim_time_recording_equals_simulate_exactly(start_node, tmp_path):
    path = tmp_path / "det.mcap"
    n = start_node("-p", "use_sim_time:=true", "-p", "real_time_factor:=0.0", "-p", "publish_rate_hz:=1000.0",
                   "-p", "stop_after_s:=4.0", "-p", "road.seed:=5", "-p", "absorber:=ines",
                   "-p", f"record.path:={path}", wait=False)
    assert n.wait(stop_after_s=4.0) == 0, n.log()
    assert "recorded" in n.log() and "0 dropped" in n.log()
    for window, sim_args in [((), ("--warmup", "0")), (("--from", "1", "--to", "4"), ("--warmup", "1"))]:
        a = json.loads(half_car("analyze", path, "--json", *window).stdout)
        s = json.loads(half_car("simulate", "--variant", "ines", "--duration", "4", "--seed", "5", "--json", *sim_args).stdout)
        assert a["source"] == "state" and a["samples"] == s["samples"]
        assert [a[k] for k in RMS] == [s[k] for k in RMS]  # exact, not approximate
    msgs = mcap_messages(path, validate_crcs=True)
    states = [d for t, _, _, d in msgs if t == "/half_car/state"]
    assert [ns(d.header.stamp) for d in states] == [k * 1_000_000 for k in range(1, 4001)]
    assert len(rosbags_messages(path)) == len(msgs)


def test_wall_clock_run_with_a_change_ended_by_sigterm(ros, start_node, collect, tmp_path):
    path = tmp_path / "wall.mcap"
    n = start_node("-p", f"record.path:={path}")
    s = collect(State, "/half_car/state", depth=1000)
    assert s.wait(100)   # a simulated second (100 Hz) before the change and after it
    _set_front_b(ros, 150.0)
    n0 = len(s.msgs)
    assert s.wait(n0 + 100)
    assert n.terminate() == 0
    msgs = mcap_messages(path, validate_crcs=True)  # complete: summary, CRCs
    rb = rosbags_messages(path)
    assert len(rb) == len(msgs)
    topics = {t for t, *_ in msgs}
    assert {"/half_car/state", "/half_car/metrics", "/parameter_events", "/diagnostics"} <= topics
    events = [d for t, _, _, d in msgs if t == "/parameter_events"]
    assert len(events) == 2 and events[0].new_parameters
    assert [(q.name, q.value.double_value) for q in events[1].changed_parameters] == [("front.b", 150.0)]
    a = json.loads(half_car("analyze", path, "--json").stdout)
    assert len(a["segments"]) == 2 and a["segments"][1]["changes"] == {"front.b": 150.0}
    assert a["segments"][0]["samples"] > 50 and a["segments"][1]["samples"] > 50
    info = json.loads(half_car("record-info", path, "--json").stdout)
    assert info["complete"] and info["rosbag2_metadata"]


def test_a_split_recording_is_whole_parts_that_hold_every_state_once(ros, start_node, collect, tmp_path):
    """record.max_duration_s:=1 on a wall-clock run of about 4 s with a change of front.b,
    ended by SIGTERM: parts run_0000.mcap, ... each complete on its own for both Python readers
    and for record-info, spanning at most 1 s of its own messages, beginning with the parameter
    events so far (so that analyze of any part alone knows the run's parameters), and together
    every State once (100 Hz stamps, no gap)."""
    path = tmp_path / "run.mcap"
    n = start_node("-p", f"record.path:={path}", "-p", "record.max_duration_s:=1.0")
    s = collect(State, "/half_car/state", depth=1000)
    assert s.wait(150)   # 1.5 simulated s (100 Hz) before the change, 2.5 after it
    _set_front_b(ros, 150.0)
    n0 = len(s.msgs)
    assert s.wait(n0 + 250)
    assert n.terminate() == 0
    files = sorted(tmp_path.glob("run*.mcap"))
    assert [f.name for f in files[:3]] == ["run_0000.mcap", "run_0001.mcap", "run_0002.mcap"], files
    assert len(files) >= 4, files
    assert not path.exists()
    assert f"(the last of {len(files)} parts)" in n.log(), n.log()
    stamps, spans, skipped_s, diag_ns = [], [], 0.0, 0
    for f in files:
        msgs = mcap_messages(f, validate_crcs=True)
        assert len(rosbags_messages(f)) == len(msgs)
        own = [m.log_time for t, _, m, _ in msgs if t != "/parameter_events"]
        assert max(own) - min(own) < 1_000_000_000, f.name
        spans.append((max(own) - min(own)) * 1e-9)
        stamps += [ns(d.header.stamp) for t, _, _, d in msgs if t == "/half_car/state"]
        # What the node counted as skipped so far (a stall of over 0.1 s on a busy machine).
        for d in (d for t, _, _, d in msgs if t == "/diagnostics"):
            diag_ns = max(diag_ns, ns(d.header.stamp))
            skipped_s = max(skipped_s, int(loop_values(d).get("skipped_steps", 0)) * 1e-3)
        events = [d for t, _, _, d in msgs if t == "/parameter_events"]
        # The first event holds every parameter (the run's start), in every part.
        assert events and len(events[0].new_parameters) > 50, f.name
        info = json.loads(half_car("record-info", f, "--json").stdout)
        assert info["complete"] and info["rosbag2_metadata"], f.name
    # Every part analyses alone from its States and the recorded parameters; the last one knows
    # of the change made before it.
    last = json.loads(half_car("analyze", files[-1], "--json").stdout)
    assert last["source"] == "state" and last["samples"] > 0, last
    before = [e for e in last["parameters"] if e["t"] <= 0.0]  # t: s since the part's first sample
    assert len(before) == 2 and before[0]["changes"]["front.b"] == 200.0 and before[1]["changes"] == {"front.b": 150.0}, before
    assert sum(g["samples"] for g in last["segments"]) == last["samples"]
    # Across the part boundaries too: increasing (none twice), no gap (States at 100 Hz) but for
    # time the node counted as skipped.
    # (Up to the last recorded /diagnostics: a skip after it is counted nowhere in the files.)
    odd = unexplained_gaps([t * 1e-9 for t in stamps if t <= diag_ns], 0.01, skipped_s)
    assert len(stamps) > 300 and not odd, (odd, skipped_s)
    # Cut at 1 s, not sooner: every part but the last spans most of a second, so the number of
    # parts follows the run's length whatever the machine's speed (but for skipped time).
    assert all(x > 0.9 - skipped_s for x in spans[:-1]), (spans, skipped_s)
