"""The suite's own waits (conftest.py), which let it pass on a busy machine: they must still
fail where the product does. A wait that never ends or never fails would hide a defect."""

import time

import pytest

from conftest import MAX_WAIT_S, log_progress, unexplained_gaps


def test_stamp_gaps_are_explained_only_by_skipped_time():
    stamps = [k * 0.01 for k in range(10)]
    assert unexplained_gaps(stamps, 0.01, 0.0) == []
    missing = stamps[:4] + stamps[5:]
    assert unexplained_gaps(missing, 0.01, 0.0)                 # a State missing, nothing skipped
    assert unexplained_gaps(missing, 0.01, 0.01)                # the node never skips less than 0.1 s
    assert unexplained_gaps(stamps[:4] + stamps[3:], 0.01, 1.0)  # a repeated stamp: never explained
    # A stall re-based the stamps 0.2 s and a fraction of a step on; the node counted 200 steps.
    jump = stamps[:5] + [t + 0.2004 for t in stamps[5:]]
    assert unexplained_gaps(jump, 0.01, 0.2) == []
    assert unexplained_gaps(jump, 0.01, 0.1)                    # more left out than counted


def test_a_log_that_only_repeats_itself_is_no_progress():
    a = "[INFO] started\n[INFO] [half_car]: t = 1.000 s, real-time factor 1.0\n[WARN] lockstep: within 1.0 s\n"
    b = a + "[INFO] [half_car]: t = 1.000 s, real-time factor 1.0\n[WARN] lockstep: within 2.0 s\n"
    assert log_progress(a) == log_progress(b)
    c = b + "[INFO] [half_car]: t = 2.000 s, real-time factor 1.0\n"
    assert log_progress(c) != log_progress(b)                   # simulated time moved
    assert log_progress(c, running=False) == log_progress(b, running=False)   # but a stopping loop must not
    assert log_progress(c + "half_car_node summary: {}\n", running=False) != log_progress(c, running=False)


def test_a_plant_that_stands_still_is_a_stall_not_a_slow_run(start_node):
    # Lockstep with no controller: the node logs every second, but its simulated time stands.
    n = start_node("-p", "sync.mode:=lockstep", "-p", "stop_after_s:=1.0")
    t0 = time.monotonic()
    with pytest.raises(AssertionError, match="made no progress for 5 s"):
        n.wait(stall_s=5.0)
    assert time.monotonic() - t0 < MAX_WAIT_S / 2, "the stall was not seen (the wait ran to its last resort)"
