"""The repo built as a ROS package by colcon (tests/colcon_ws.sh), and the sourced environment of
its install space: fixtures for test_colcon.py and test_launch.py."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def install():
    r = subprocess.run(["bash", str(ROOT / "tests" / "colcon_ws.sh")], capture_output=True, text=True, timeout=3600)
    assert r.returncode == 0, f"tests/colcon_ws.sh failed:\n{r.stderr[-4000:]}"
    return Path(r.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="session")
def sourced(install):
    """The environment a user has after `source install/setup.bash` on top of their ROS install (here
    the test venv, the prefix of rclpy and, when installed, of the ros2 CLI and launch)."""
    underlay = {**os.environ, "AMENT_PREFIX_PATH": str(Path(sys.executable).parent.parent)}
    out = subprocess.run(["bash", "-c", f'source "{install}/setup.bash" && env -0'], capture_output=True, check=True,
                         timeout=60, env=underlay).stdout
    return dict(kv.split("=", 1) for kv in out.decode().split("\0") if "=" in kv)
