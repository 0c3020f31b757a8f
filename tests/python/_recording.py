"""Helpers for the recording tests: run the half_car binary, read MCAP files back."""
import json
import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("HALF_CAR_BIN", ROOT / "target" / "release" / "half_car"))


def half_car(*args, check=True):
    """Run `half_car ARGS...`; return the CompletedProcess (text)."""
    return subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True, check=check, timeout=300)


def record_demo(out, *args):
    """Record a simulated run; return the driver's JSON summary."""
    p = half_car("record-demo", "--out", out, *args)
    return json.loads(p.stdout)


def mcap_messages(path, validate_crcs=True):
    """All messages decoded by mcap + mcap-ros2-support: list of (topic, schema, message, decoded)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=validate_crcs, decoder_factories=[DecoderFactory()])
        return [(ch.topic, sc, m, d) for sc, ch, m, d in reader.iter_decoded_messages(log_time_order=False)]


def mcap_stream_messages(source, decode=True):
    """Messages of a possibly cut-off file (a path, or a binary stream), read front to back until
    the cut: (messages, error); each message (topic, schema, message, decoded or None)."""
    from mcap.reader import NonSeekingReader
    from mcap_ros2.decoder import DecoderFactory

    out, err = [], None
    f = open(source, "rb") if isinstance(source, (str, os.PathLike)) else source
    with f:
        reader = NonSeekingReader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        try:
            if decode:
                for sc, ch, m, d in reader.iter_decoded_messages(log_time_order=False):
                    out.append((ch.topic, sc, m, d))
            else:
                for sc, ch, m in reader.iter_messages(log_time_order=False):
                    out.append((ch.topic, sc, m, None))
        except Exception as e:  # the cut: an incomplete record at the end
            err = e
    return out, err


def rosbags_messages(path):
    """All messages decoded by rosbags from the file's embedded schemas: list of (topic, msgtype, ns, msg)."""
    from rosbags.highlevel import AnyReader

    out = []
    with AnyReader([Path(path)]) as reader:
        for conn, ts, raw in reader.messages(connections=reader.connections):
            out.append((conn.topic, conn.msgtype, ts, reader.deserialize(raw, conn.msgtype)))
    return out


def ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec
