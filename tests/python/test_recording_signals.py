"""Durability: a recorder process ended by SIGTERM leaves a complete, CRC-valid file; one
killed by SIGKILL leaves everything up to its last chunk flush (at most the last second lost)."""
import json
import signal
import subprocess
import time

from conftest import STALL_S, wait_until
from _recording import BIN, half_car, mcap_messages, mcap_stream_messages, ns, rosbags_messages

DT_NS = 1_000_000


def start(out):
    """A real-time run (1 simulated s per wall s) that would last a minute."""
    p = subprocess.Popen(
        [str(BIN), "record-demo", "--out", str(out), "--duration", "60", "--real-time-factor", "1", "--seed", "9"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    line = p.stderr.readline()  # "recording PATH" once the recorder runs
    assert line.startswith("recording"), line
    return p


def flushed(out, states):
    """Wait until the chunks flushed to `out` (every 0.5 s) hold `states` States: the run is
    waited for however slowly it goes, and fails only if the file stops growing."""
    def count():
        return sum(1 for t, *_ in mcap_stream_messages(out)[0] if t == "/state")
    assert wait_until(lambda: count() >= states, lambda: out.stat().st_size), f"{count()} States flushed, then no growth"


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


def test_sigkill_loses_at_most_the_last_second(tmp_path):
    out = tmp_path / "kill.mcap"
    p = start(out)
    flushed(out, 2000)
    killed_at = time.time_ns()
    p.kill()
    p.wait(timeout=STALL_S)
    assert p.returncode == -signal.SIGKILL
    msgs, err = mcap_stream_messages(out)
    assert err is not None  # no summary: the file was cut
    states = [(m, d) for t, _, m, d in msgs if t == "/state"]
    assert len(states) > 1000
    # What was flushed is intact and gapless from the start.
    assert [ns(d.header.stamp) for _, d in states] == [k * DT_NS for k in range(1, len(states) + 1)]
    last_logged = states[-1][0].log_time
    assert killed_at - last_logged <= 1_000_000_000, f"{(killed_at - last_logged) / 1e9:.3f} s lost"
    events = [d for t, _, _, d in msgs if t == "/parameter_events"]
    assert len(events) == 1
    # The analysis reads the cut file too, with a warning.
    a = half_car("analyze", out, "--json")
    assert "not a finished recording" in a.stderr
    assert json.loads(a.stdout)["samples"] == len(states)
