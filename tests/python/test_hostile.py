"""Hostile participants on the graph (issue 12): any node on the domain can set parameters and
publish on the plant's topics. Each test is one item of the issue, done as an attacker would,
on the real node; each failed on the node before the fixes (see the report of the branch that
added them: run with HALF_CAR_NODE_BIN=<old build> to see which).

Items 5 (corrupt recordings given to record-info / analyze) and the recording parts of 8 are the
Rust tests tests/recording_damage.rs and tests/fuzz.rs.
"""

import os
import struct
import time
from pathlib import Path

from conftest import (STALL_S, call, counted, header, matched, publish_until, reliable, skipped_s, spin_for, spin_until,
                      stamp_s, unexplained_gaps)
from _recording import half_car, mcap_messages
from diagnostic_msgs.msg import DiagnosticArray
from half_car_msgs.msg import ActuatorForce, State
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters, SetParametersAtomically
from test_node_params import N, dbl, get, intp, set_each, strp

# The node's defaults (params/default.yaml): the limits an attacker meets.
MAX_FORCE = 10_000.0
LOAD_TIMEOUT_S = 10.0


def deep_client(ros, srv_type, name):
    """A client that keeps 1024 replies: rclpy's default keeps 10 and, in a burst, drops the
    replies it has not taken yet (15 of 1000 arrived from this node, 841 from an rclpy
    server), which is the client's choice, not the node's."""
    return ros.create_client(srv_type, name, qos_profile=reliable(1024))


def rss_kib(pid):
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError("no VmRSS")












def mcap_records(b):
    """Top-level records of an MCAP file as (offset, opcode): magic, then op u8, len u64, body."""
    out, at = [], 8
    while at + 9 <= len(b):
        op, n = b[at], struct.unpack_from("<Q", b, at + 1)[0]
        out.append((at, op))
        at += 9 + n
    return out


def with_chunk_uncompressed_size(src, size):
    """The recording `src` with its first chunk's uncompressed_size field set to `size` (after
    op, length, message start and end time)."""
    b = bytearray(src)
    at = next(o for o, op in mcap_records(b) if op == 0x06)
    struct.pack_into("<Q", b, at + 9 + 16, size)
    return bytes(b)


# ---- 1. File disclosure ----

def test_1_a_refused_road_file_tells_nothing_of_the_file_or_whether_it_exists(ros, start_node, tmp_path):
    root, outside = tmp_path / "root", tmp_path / "outside"
    root.mkdir()
    outside.mkdir()
    (root / "adir").mkdir()
    secrets = ["S3CRET-ONE-7d1c", "S3CRET-TWO-42aa", "S3CRET-THREE-b0b0"]
    # What the old node quoted: a first line that is no CSV header, and the second line of one
    # that is (through "zf = '...' is not a number").
    (outside / "shadow_like").write_text(f"{secrets[0]}:x:0:0\n{secrets[1]}\n")
    (outside / "csv_like.csv").write_text(f"t,zf\n0,{secrets[2]}\n")
    (root / "notroad.csv").write_text(f"t,zf\n0,{secrets[2]}\n")
    (root / "road.csv").write_text("t,zf\n0,0.01\n1000,0.01\n")
    n = start_node(cwd=root)

    def refusal(path):
        (r,) = set_each(ros, strp("road.file", str(path)))
        assert r.successful, r.reason  # only a name, read when the file source is chosen
        (r,) = set_each(ros, strp("road.source", "file"))
        assert not r.successful, f"{path} was read"
        return r.reason

    hidden = [outside / "shadow_like", outside / "csv_like.csv", root / "nope.csv", root / "adir",
              Path("/nonexistent/dir/x.csv"), outside]
    if Path("/etc/shadow").exists():
        hidden.insert(0, Path("/etc/shadow"))
    reasons = {str(p): refusal(p) for p in hidden}
    # One text for absent, outside the roots and not a regular file: only the path differs.
    texts = {r.replace(p, "PATH") for p, r in reasons.items()}
    assert len(texts) == 1, "\n".join(f"{p}: {r}" for p, r in reasons.items())
    # A file under the roots that is no road is refused with the kind of problem, not its text.
    inside = refusal(root / "notroad.csv")
    log = n.log()
    for s in secrets:
        assert all(s not in r for r in reasons.values()) and s not in inside, inside
        assert s not in log, f"{s} is in the node's log (and so on /rosout)"
    # The policy is no blanket refusal: a road under the roots loads.
    (r,) = set_each(ros, strp("road.file", str(root / "road.csv")))
    (r2,) = set_each(ros, strp("road.source", "file"))
    assert r.successful and r2.successful, (r.reason, r2.reason)


# ---- 2. Crash and hang through road.file ----

def test_2_a_fifo_a_device_and_corrupt_recordings_are_refused_in_time_and_the_node_stays_up(ros, start_node, tmp_path):
    root = tmp_path / "root"
    root.mkdir()
    os.mkfifo(root / "road.csv")
    (root / "zero.csv").symlink_to("/dev/zero")
    demo = tmp_path / "demo.mcap"
    half_car("record-demo", "--out", demo, "--duration", "0.5")
    good = demo.read_bytes()
    (root / "garbage_size.mcap").write_bytes(with_chunk_uncompressed_size(good, 0xFFFF_FFFF_FFFF_FF00))
    (root / "size_1e8.mcap").write_bytes(with_chunk_uncompressed_size(good, 100_000_000))
    n = start_node(cwd=root)
    rss0 = rss_kib(n.proc.pid)
    client = deep_client(ros, SetParametersAtomically, f"{N}/set_parameters_atomically")
    assert client.wait_for_service(timeout_sec=STALL_S)
    for name in ("road.csv", "zero.csv", "garbage_size.mcap", "size_1e8.mcap"):
        # Timed from the request on a client already matched (no discovery in the figure): the
        # node's bound is its load timeout, plus at most 5 s holding the reply until the
        # client's reply reader matched (src/ros/service.rs).
        t0 = time.monotonic()
        f = client.call_async(SetParametersAtomically.Request(parameters=[strp("road.source", "file"),
                                                                          strp("road.file", str(root / name))]))
        assert spin_until(ros, f.done, stall_s=LOAD_TIMEOUT_S + 5 + STALL_S), f"{name}: no answer"
        took = time.monotonic() - t0
        r = f.result().result
        assert not r.successful, name
        assert took < LOAD_TIMEOUT_S + 5 + 5, f"{name}: answered after {took:.1f} s"
        assert n.proc.poll() is None, f"{name}: the node died:\n{n.log()[-3000:]}"
        # The parameter services still answer, and nothing changed.
        assert get(ros, "road.source")["road.source"] == "iso8608", name
    ros.destroy_client(client)
    assert rss_kib(n.proc.pid) - rss0 < 100 * 1024, "RSS grew by more than 100 MiB"
    # SIGTERM still stops it, with a complete recording (CRCs checked by an independent reader).
    assert n.terminate() == 0
    msgs = mcap_messages(tmp_path / "node0.mcap", validate_crcs=True)
    assert sum(1 for t, *_ in msgs if t == "/half_car/state") > 10


# ---- 3. One finite sample must not freeze the plant ----

def test_3_a_huge_force_is_saturated_time_runs_on_and_no_burst_follows(ros, start_node, collect):
    start_node()
    pub = ros.create_publisher(ActuatorForce, "/half_car/actuator_force", reliable())
    s = collect(State, "/half_car/state", depth=1000)
    d = collect(DiagnosticArray, "/diagnostics")
    span = lambda got: stamp_s(got[-1].header.stamp) - stamp_s(got[0].header.stamp) if len(got) > 1 else 0.0
    try:
        matched(ros, pub)
        assert s.wait(10)
        for f in (1e12, 1e300):
            # Sent at 50 Hz until the plant has run on by 1 simulated s with the force held (the
            # old node froze its time here): a wrong answer within 1000 States fails.
            n0 = len(s.msgs)
            held = lambda: [m for m in s.msgs[n0:] if m.front_actuator_force != 0.0]
            assert publish_until(ros, pub, lambda: ActuatorForce(header=header(ros), front=f, rear=-f),
                                 lambda: held() and span(s.msgs[n0:]) > 1.0, lambda: len(s.msgs),
                                 lambda: len(s.msgs) > n0 + 1000), (f, len(s.msgs) - n0, span(s.msgs[n0:]))
            assert all(m.front_actuator_force == MAX_FORCE and m.rear_actuator_force == -MAX_FORCE for m in held()), \
                (f, {(m.front_actuator_force, m.rear_actuator_force) for m in s.msgs[n0:]})
        assert counted(ros, d, "actuator_saturated", 2) >= 2
        # A finite command after them: states go on at 100 Hz, no catch-up burst. Judged by the
        # times the node wrote them (the DDS source timestamps: a slow probe that takes a
        # backlog at once does not look like a burst) over the next 2 simulated s.
        spin_for(ros, 0.5)
        n0 = len(s.msgs)
        skipped0 = skipped_s(d, -1)
        t0 = time.time_ns()
        pub.publish(ActuatorForce(header=header(ros), front=100.0, rear=100.0))
        assert spin_until(ros, lambda: span(s.msgs[n0:]) >= 2.0, lambda: len(s.msgs)), "the States stopped"
        got, sent = s.msgs[n0:], s.sent_ns[n0:]
        # Time runs on: every State once, 10 ms apart (but for time the node counted as skipped).
        assert d.wait(len(d.msgs) + 1)
        skipped = skipped_s(d, -1) - skipped0
        odd = unexplained_gaps([stamp_s(m.header.stamp) for m in got], 0.01, skipped)
        assert not odd, (odd, skipped)
        # No burst: in any 100 ms of the node's time it wrote at most 100 ms of States plus one
        # late tick's catch-up (at most 0.1 s: 10 more). A busy machine makes it write later,
        # never more at once.
        windows = {}
        for t in sent:
            k = (t - t0) // 100_000_000
            windows[k] = windows.get(k, 0) + 1
        assert max(windows.values()) <= 25, windows
    finally:
        ros.destroy_publisher(pub)


def test_3_a_huge_road_sample_is_refused_counted_and_time_runs_on(road_topic_plant):
    plant = road_topic_plant()
    plant.hold(0.01, 0.01)
    n0 = len(plant.states.msgs)
    for z in (1e12, 1e300):
        plant.publish(z, z)
        spin_for(plant.probe, 0.05)
    assert plant.counted("road_rejected_too_high", 2) == 2
    # Time runs on (the old node froze here) on the last good sample.
    plant.advance(1.0)
    got = plant.states.msgs[n0:]
    assert all(m.front_road_z == 0.01 for m in got), {m.front_road_z for m in got}


# ---- 4. Memory exhaustion through parameter strings ----

def test_4_megabyte_strings_are_refused_with_memory_and_log_bounded(ros, start_node):
    n = start_node()
    (d,) = call(ros, DescribeParameters, f"{N}/describe_parameters", DescribeParameters.Request(names=["road.file"])).descriptors
    assert "at most 4096 characters" in d.additional_constraints, d.additional_constraints
    huge = "x" * (1 << 20)
    client = deep_client(ros, SetParameters, f"{N}/set_parameters")
    import rclpy

    def flood(sets):
        """`sets` sets of a 1 MiB road.file, 20 outstanding at a time; their reasons. Ends when
        every set is answered, or when no answer came for a third of STALL_S (20 s: what is
        still outstanding then was lost for good, and lost requests do not come back)."""
        reasons, pending, sent = [], [], 0
        answered = time.monotonic()
        while (sent < sets or pending) and time.monotonic() - answered < STALL_S / 3:
            while sent < sets and len(pending) < 20:
                pending.append(client.call_async(SetParameters.Request(parameters=[strp("road.file", huge)])))
                sent += 1
            rclpy.spin_once(ros, timeout_sec=0.05)
            for f in [f for f in pending if f.done()]:
                pending.remove(f)
                reasons.append(f.result().results[0].reason)
                answered = time.monotonic()
        return reasons

    try:
        assert client.wait_for_service(timeout_sec=STALL_S)
        rss0, log0 = rss_kib(n.proc.pid), len(n.log())
        reasons = flood(1200)
        rss = rss_kib(n.proc.pid) / 1024
        log_growth = len(n.log()) - log0
        print(f"RSS {rss0 / 1024:.0f} -> {rss:.0f} MiB over 1200 sets, {len(reasons)} answered")
    finally:
        ros.destroy_client(client)
    # The DDS buffers (fragments, the requests the reader keeps, the allocator's free lists)
    # fill over the first several hundred sets and then stay (measured: about 210 MiB after
    # 800 sets, the same after 2,400). The old node kept about 2 MiB per set (2.4 GiB here) and
    # wrote 1 MB of log per set.
    assert rss < 400, f"RSS {rss:.0f} MiB after 1200 sets of 1 MiB"
    assert log_growth < 1200 * 2000, f"{log_growth} bytes of log for 1200 sets"
    # Known gap: under this flood RustDDS loses a few requests (1-3 of 400 measured); the
    # others are all answered.
    assert len(reasons) >= 1188, f"{len(reasons)} of 1200 answered"
    assert all(r and len(r) < 1000 for r in reasons), (len(reasons[0]), reasons[0][:300])
    assert "at most 4096" in reasons[0], reasons[0]
    assert get(ros, "road.file")["road.file"] == ""


# ---- 6. Lost parameter replies ----

def test_6_a_burst_of_a_thousand_sets_is_answered_whole(ros, start_node):
    n = start_node()
    import re
    from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
    # A client that keeps every reply until it is taken: with rclpy's default (keep last 10)
    # the client itself drops the replies it has not taken yet (10 of 1000 arrived although
    # the node wrote all 1000), which no server can prevent.
    keep_all = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL)
    client = ros.create_client(SetParameters, f"{N}/set_parameters", qos_profile=keep_all)
    try:
        assert client.wait_for_service(timeout_sec=STALL_S)
        values = [150.0 + 0.001 * k for k in range(1000)]
        futures = [client.call_async(SetParameters.Request(parameters=[dbl("front.b", v)])) for v in values]
        # Until every one is answered, or no answer came for STALL_S.
        done = lambda: sum(f.done() for f in futures)
        spin_until(ros, lambda: done() == len(futures), done)
        answered = [f for f in futures if f.done()]
    finally:
        ros.destroy_client(client)
    # Every request answered: applied, or refused with the reason (queue full: busy; lost unread
    # by the DDS reader on a loaded machine: lost). The node used to take a burst's first part,
    # answer it, and meanwhile lose 14 to 210 of the rest without a word.
    assert len(answered) == 1000, f"{len(answered)} of 1000 answered"
    ok = [f.result().results[0] for f in futures]
    assert all(r.successful or "busy" in r.reason or "lost this request" in r.reason for r in ok), {r.reason for r in ok}
    # How many are lost depends on the machine's load (0 idle; up to 137 of 1000 measured while
    # soaks and builds shared the two cores): the bar is the answer, not the share applied.
    applied = [v for v, r in zip(values, ok) if r.successful]
    assert applied, "none applied"
    # Applied in the order sent: the last one applied holds.
    held = get(ros, "front.b")["front.b"]
    assert held == applied[-1], (held, applied[-1])
    # The node's own count (said in the log when it stops): a reply written for every request
    # that reached it, taken or lost unread (a gap in the client's sequence numbers), and as
    # many lost as the client saw refused so.
    n.terminate()
    m = re.search(r"parameter services: (\d+) requests taken, (\d+) lost before they were taken \(refused\), (\d+) replies written, (\d+) not sent", n.log())
    assert m, n.log()[-2000:]
    taken, lost, written, unsent = map(int, m.groups())
    assert taken + lost >= 1001 and written == taken + lost and unsent == 0, m.group(0)
    assert lost == sum("lost this request" in r.reason for r in ok), m.group(0)
    print(m.group(0))


def test_6_large_replies_are_answered_or_refused_and_the_client_is_served_after(ros, start_node):
    start_node()
    client = deep_client(ros, DescribeParameters, f"{N}/describe_parameters")
    try:
        assert client.wait_for_service(timeout_sec=STALL_S)

        def describe(names):
            f = client.call_async(DescribeParameters.Request(names=names))
            assert spin_until(ros, f.done), f"no reply to a describe of {len(names)} names"
            return f.result().descriptors

        # The longest description, 256 times: a reply of about 100 KB.
        many = describe(["road.gq_n0"] * 256)
        assert len(many) in (0, 256) and all("ISO 8608" in x.description for x in many)
        # More names than a request may carry: answered, empty.
        assert len(describe(["front.b"] * 5000)) == 0
        # The same client is still served.
        (one,) = describe(["front.b"])
        assert "inertance" in one.description
    finally:
        ros.destroy_client(client)
    r = call(ros, GetParameters, f"{N}/get_parameters", GetParameters.Request(names=["road.file"] * 256))
    assert len(r.values) in (0, 256)


# ---- 7. One future stamp must not block the road ----

def test_7_a_sample_stamped_an_hour_ahead_is_refused_and_later_ones_apply(road_topic_plant):
    plant = road_topic_plant()
    s = plant.states
    plant.hold(0.01, 0.01)
    plant.publish(0.5, 0.5, shift_s=3600.0)
    spin_for(plant.probe, 0.1)
    plant.hold(0.02, 0.02)
    assert all(m.front_road_z != 0.5 for m in s.msgs)
    assert plant.counted("road_rejected_future", 1) == 1
    assert int(plant.status()["road_rejected_out_of_order"]) == 0


# ---- 8. Minor: integer range, stamp, undecodable samples ----

def test_8_a_seed_past_2_to_the_53_is_refused(ros, start_node):
    start_node()
    (r,) = set_each(ros, intp("road.seed", 2**53 + 1))
    assert not r.successful and "road.seed" in r.reason, r.reason
    (r,) = set_each(ros, intp("road.seed", 2**53))
    assert r.successful, r.reason


def test_8_a_stamp_with_nanosec_of_a_second_or_more_is_refused_and_counted(road_topic_plant):
    plant = road_topic_plant()
    plant.hold(0.01, 0.01)
    for ns in (1_000_000_000, 4_294_967_295):
        m = plant.sample(0.03, 0.03)
        m.header.stamp.sec -= 1  # the same instant, written with nanosec past a second
        m.header.stamp.nanosec = ns
        plant.pub.publish(m)
    assert plant.counted("road_rejected_bad_stamp", 2) == 2
    plant.advance(0.1)
    assert all(m.front_road_z != 0.03 for m in plant.states.msgs)


def test_8_undecodable_samples_are_counted_and_the_next_good_one_applies(ros, road_topic_plant):
    plant = road_topic_plant()
    road, s = plant.pub, plant.states
    force = ros.create_publisher(ActuatorForce, "/half_car/actuator_force", reliable())
    cdr_le = b"\x00\x01\x00\x00"  # the encapsulation header of little-endian CDR
    garbage = [
        cdr_le + b"\x01\x02\x03",  # cut inside the stamp
        cdr_le + b"\x00" * 8 + struct.pack("<I", 0xFFFF_FFF0) + b"abc",  # frame_id of 4 GiB
        b"\x07\x07\x07\x07" + b"\x00" * 40,  # an encapsulation no decoder knows
    ]
    try:
        matched(ros, force)
        plant.hold(0.01, 0.01)
        for g in garbage:
            road.publish(g)
            force.publish(g)
        plant.publish(0.04, 0.04)
        assert plant.shows(0.04), s.msgs[-1].front_road_z
        assert plant.counted("road_rejected_undecodable", 3) == 3
        assert plant.counted("actuator_rejected_undecodable", 3) == 3
    finally:
        ros.destroy_publisher(force)
