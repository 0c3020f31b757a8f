"""The repo as a ROS package: `colcon build` of a workspace holding it (tests/colcon_ws.sh) installs
the node into an ament index, and the installed node runs the way `ros2 run half_car half_car_node`
starts it (found through the index of the sourced workspace, not through the repo)."""

import hashlib
import os
import tomllib
from pathlib import Path

from catkin_pkg.package import parse_package

from conftest import ROOT, NODE_BIN

EXECUTABLES = ["half_car_node", "skyhook_controller"]


def _indexed(sourced, monkeypatch):
    import ament_index_python
    monkeypatch.setenv("AMENT_PREFIX_PATH", sourced["AMENT_PREFIX_PATH"])
    return ament_index_python


def _executable(ament_index, package, name):
    # What `ros2 run` does (ros2run.api.get_executable_path): <prefix of package>/lib/<package>/<name>.
    path = Path(ament_index.get_package_prefix(package)) / "lib" / package / name
    assert path.is_file() and os.access(path, os.X_OK), f"{path}: not an executable"
    return path


def _sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_package_xml_agrees_with_cargo_toml():
    pkg = parse_package(ROOT / "package.xml")
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())["package"]
    assert pkg.get_build_type() == "ament_cargo"
    assert (pkg.name, pkg.version) == (cargo["name"], cargo["version"])
    assert [str(x) for x in pkg.licenses] == [cargo["license"]]
    assert pkg.description == cargo["description"]


def test_ament_index_lists_the_package_and_its_executables(install, sourced, monkeypatch):
    idx = _indexed(sourced, monkeypatch)
    prefixes = idx.get_packages_with_prefixes()
    assert Path(prefixes.get("half_car", "")) == install / "half_car", prefixes
    assert Path(prefixes.get("half_car_msgs", "")) == install / "half_car_msgs", prefixes
    assert (install / "half_car/share/ament_index/resource_index/packages/half_car").is_file()
    for name in EXECUTABLES:
        # The installed binary is the release build of this tree, not a stale copy.
        assert _sha256(_executable(idx, "half_car", name)) == _sha256(NODE_BIN.parent / name), name
    share = Path(idx.get_package_share_directory("half_car"))
    for d in ["params", "launch_scripts", "launch"]:
        here = sorted(p.relative_to(ROOT / d) for p in (ROOT / d).rglob("*") if p.is_file())
        there = sorted(p.relative_to(share / d) for p in (share / d).rglob("*") if p.is_file())
        assert there == here, d
        for rel in here:
            assert (share / d / rel).read_bytes() == (ROOT / d / rel).read_bytes(), rel
    assert parse_package(share / "package.xml").name == "half_car"
    # The interface package was built by the same colcon run, for Python too.
    assert (install / "half_car_msgs/lib/python3.11/site-packages/half_car_msgs/msg/_metrics.py").is_file()


def test_installed_node_runs_like_ros2_run(install, sourced, monkeypatch, ros, start_node, tmp_path):
    from test_node_params import get
    idx = _indexed(sourced, monkeypatch)
    exe = _executable(idx, "half_car", "half_car_node")
    ines = Path(idx.get_package_share_directory("half_car")) / "params" / "ines.yaml"
    # Started from elsewhere than the repo, with the sourced workspace's environment only.
    n = start_node("--params-file", str(ines), "-p", "speed:=21.5", exe=exe, env=sourced, cwd=tmp_path)
    assert get(ros, "absorber", "speed") == {"absorber": "ines", "speed": 21.5}
    assert n.terminate() == 0, n.log()
