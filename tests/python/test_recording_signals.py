"""Durability: a recorder process ended by SIGTERM leaves a complete, CRC-valid file; one
killed by SIGKILL leaves everything up to its last chunk flush, intact and gapless. (How much a
SIGKILL loses is the time since that flush: 0.1-0.3 s measured on a quiet machine, more when the
writer thread, at nice 10, waits for a busy machine's CPU; docs/recording.md. Not a bar here.)"""
import io
import json
import signal
import subprocess
import time

from conftest import STALL_S, wait_until
from _recording import BIN, half_car, mcap_messages, mcap_stream_messages, ns, rosbags_messages

DT_NS = 1_000_000


def start(out):
    """A real-time run (1 simulated s per wall s) that would last ten minutes."""
    p = subprocess.Popen(
        [str(BIN), "record-demo", "--out", str(out), "--duration", "600", "--real-time-factor", "1", "--seed", "9"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    line = p.stderr.readline()  # "recording PATH" once the recorder runs
    assert line.startswith("recording"), line
    return p


def flushed(out, states):
    """Wait until the chunks flushed to `out` (every 0.5 s) hold `states` States: the run is
    waited for however slowly it goes, and fails only if the file stops growing. Each look reads
    a copy of the file as it is (a reader that follows the growing file could chase it for good)."""
    def count():
        return sum(1 for t, *_ in mcap_stream_messages(io.BytesIO(out.read_bytes()), decode=False)[0] if t == "/state")
    assert wait_until(lambda: count() >= states, lambda: out.stat().st_size), f"{count()} States flushed, then no growth"
    return count()


def test_sigterm_finishes_a_complete_crc_valid_file(tmp_path):
    out = tmp_path / "term.mcap"
    p = start(out)
    flushed(out, 2000)
    p.send_signal(signal.SIGTERM)
    stdout, _ = p.communicate(timeout=STALL_S)
    assert p.returncode == 0
    summary = json.loads(stdout)
    assert summary["interrupted"] and summary["error"] is None and summary["dropped_full"] == 0
    n_state = summary["counts"]["/state"]
    assert n_state >= 2000
    msgs = mcap_messages(out, validate_crcs=True)  # needs the summary and footer
    states = [d for t, _, _, d in msgs if t == "/state"]
    assert len(states) == n_state
    assert [ns(d.header.stamp) for d in states] == [k * DT_NS for k in range(1, n_state + 1)]
    assert len(rosbags_messages(out)) == len(msgs) == summary["written"]
    info = json.loads(half_car("record-info", out, "--json").stdout)
    assert info["complete"] and info["truncated"] is None


def test_sigkill_keeps_every_flushed_message_intact(tmp_path):
    out = tmp_path / "kill.mcap"
    p = start(out)
    seen = flushed(out, 2000)
    killed_at = time.time_ns()
    p.kill()
    p.wait(timeout=STALL_S)
    assert p.returncode == -signal.SIGKILL
    msgs, err = mcap_stream_messages(out)
    assert err is not None  # no summary: the file was cut
    states = [(m, d) for t, _, m, d in msgs if t == "/state"]
    assert len(states) >= seen, f"{seen} States had been flushed before the kill; {len(states)} read back"
    # What was flushed is intact and gapless from the start.
    assert [ns(d.header.stamp) for _, d in states] == [k * DT_NS for k in range(1, len(states) + 1)]
    print(f"SIGKILL lost the last {(killed_at - states[-1][0].log_time) / 1e9:.3f} s")
    events = [d for t, _, _, d in msgs if t == "/parameter_events"]
    assert len(events) == 1
    # The analysis reads the cut file too, with a warning.
    a = half_car("analyze", out, "--json")
    assert "not a finished recording" in a.stderr
    assert json.loads(a.stdout)["samples"] == len(states)
