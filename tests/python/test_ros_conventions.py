"""The conventions every rclcpp node keeps, as the real `ros2` CLI and launch files rely on them:
a parameter dump nests and reloads unchanged, `use_sim_time` is declared and means sim time, a
`/**` section may carry other nodes' parameters, parameter-file errors say once what was wrong and
where the file was looked for, `--help`/`--version` answer without starting a node, and
package.xml names every interface package the node speaks."""

import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from conftest import NODE_BIN, ROOT, STALL_S, call, node_names, wait_until
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

ROS2 = Path(sys.executable).parent / "ros2"
SKYHOOK = NODE_BIN.parent / "skyhook_controller"


def all_parameters(ros, fqn="/half_car"):
    names = list(call(ros, ListParameters, f"{fqn}/list_parameters", ListParameters.Request()).result.names)
    values = call(ros, GetParameters, f"{fqn}/get_parameters", GetParameters.Request(names=names)).values
    return {n: {1: v.bool_value, 2: v.integer_value, 3: v.double_value, 4: v.string_value}[v.type]
            for n, v in zip(names, values)}


def nested(params):
    """The parameters as `ros2 param dump` nests them (ros2param's insert_dict): a name that is also
    the prefix of another cannot be written, and fails as the CLI fails on it."""
    out = {}
    for name, value in sorted(params.items()):
        d = out
        *path, leaf = name.split(".")
        for key in path:
            d = d.setdefault(key, {})
            if not isinstance(d, dict):
                raise TypeError(f"'{name}': '{key}' is a parameter and also the prefix of another")
        if isinstance(d.get(leaf), dict):
            raise TypeError(f"'{name}' is a parameter and also the prefix of another")
        d[leaf] = value
    return out


def as_parameter(name, v):
    """A Parameter of `v`'s own type (bool before int: a bool is an int in Python)."""
    from test_node_params import dbl, intp, strp
    if isinstance(v, bool):
        return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=v))
    return (intp if isinstance(v, int) else dbl if isinstance(v, float) else strp)(name, v)


def flat(d, prefix=""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from flat(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


def test_a_dump_nests_and_reloads_unchanged_by_params_file_and_by_load(ros, start_node, tmp_path):
    n = start_node("-p", "record.enabled:=false")
    r = call(ros, SetParameters, "/half_car/set_parameters",
             SetParameters.Request(parameters=[as_parameter("speed", 22.0), as_parameter("front.b", 150.0)]))
    assert all(x.successful for x in r.results), r.results
    before = all_parameters(ros)
    dump = tmp_path / "dump.yaml"
    dump.write_text(yaml.safe_dump({"/half_car": {"ros__parameters": nested(before)}}))
    assert n.terminate() == 0, n.log()
    assert wait_until(lambda: "/half_car" not in node_names(ros))
    # Reloaded by --params-file: the same values, every one.
    n = start_node("--params-file", str(dump))
    assert all_parameters(ros) == before
    # And by `ros2 param load` (a set_parameters request per parameter, as the CLI sends them).
    leaves = [as_parameter(k, v) for k, v in flat(yaml.safe_load(dump.read_text())["/half_car"]["ros__parameters"])]
    r = call(ros, SetParameters, "/half_car/set_parameters", SetParameters.Request(parameters=leaves))
    assert [x.reason for x in r.results if not x.successful] == []
    assert all_parameters(ros) == before
    assert n.terminate() == 0, n.log()


@pytest.mark.skipif(not ROS2.exists(), reason="the real ros2 CLI is not installed: HALF_CAR_ROS2_TOOLS=DIR bash "
                                              "tests/setup_env.sh installs it (README, 'Launch files')")
def test_the_real_cli_dumps_and_the_dump_reloads(ros, start_node, tmp_path):
    cli = lambda *a: subprocess.run([str(ROS2), *a], capture_output=True, text=True, timeout=STALL_S, cwd=tmp_path)
    n = start_node("-p", "record.enabled:=false", "-p", "speed:=19.5")
    d = cli("param", "dump", "/half_car")
    assert d.returncode == 0 and d.stdout.startswith("/half_car:"), d.stdout + d.stderr
    (tmp_path / "dump.yaml").write_text(d.stdout)
    assert n.terminate() == 0, n.log()
    assert wait_until(lambda: "/half_car" not in node_names(ros))
    n = start_node("--params-file", str(tmp_path / "dump.yaml"))
    assert cli("param", "dump", "/half_car").stdout == d.stdout
    load = cli("param", "load", "/half_car", "dump.yaml")
    assert load.returncode == 0 and "failed" not in load.stdout.lower() and "successful" in load.stdout, load.stdout
    assert cli("param", "dump", "/half_car").stdout == d.stdout
    assert n.terminate() == 0, n.log()


def test_use_sim_time_runs_on_sim_time_and_the_old_names_are_refused_with_the_new(ros, start_node, collect):
    from rosgraph_msgs.msg import Clock
    clock = collect(Clock, "/clock")
    n = start_node("-p", "use_sim_time:=true", "-p", "record.enabled:=false")
    assert clock.wait(5), n.log()
    assert all_parameters(ros)["use_sim_time"] is True
    assert n.terminate() == 0, n.log()
    for old, new in [("sim_time:=true", "use_sim_time"), ("sync:=lockstep", "sync.mode")]:
        n = start_node("-p", old, wait=False)
        assert n.wait(running=False) == 2
        assert f"now called '{new}'" in n.log(), n.log()


def test_a_wildcard_section_may_carry_other_nodes_parameters_a_named_one_may_not(start_node, tmp_path):
    shared = tmp_path / "shared.yaml"
    shared.write_text("/**:\n  ros__parameters:\n    use_sim_time: true\n    c_sky: 1500.0\n"
                      "    planner: {horizon_s: 2.0}\n")
    n = start_node("--params-file", str(shared))
    log = n.log()
    assert re.search(r"\[INFO\].*parameters 'c_sky', 'planner.horizon_s' of the /\*\* section of .*shared.yaml: "
                     r"not this node's, ignored", log), log
    # An old name is not left out unseen: refused with its new name, also in a /** section.
    old = tmp_path / "old.yaml"
    old.write_text("/**:\n  ros__parameters:\n    sync: lockstep\n")
    n2 = start_node("--params-file", str(old), "-r", "__node:=old_names", fqn="/old_names", wait=False)
    assert n2.wait(running=False) == 2 and "now called 'sync.mode'" in n2.log(), n2.log()
    assert "'planner.horizon_s'" in log, log
    assert n.terminate() == 0, n.log()
    named = tmp_path / "named.yaml"
    named.write_text("half_car:\n  ros__parameters:\n    c_sky: 1500.0\n")
    n = start_node("--params-file", str(named), wait=False)
    assert n.wait(running=False) == 2 and "unknown parameter 'c_sky'" in n.log(), n.log()
    # A file with no section for this node is skipped, as rclcpp skips it, but said at WARN.
    other = tmp_path / "other.yaml"
    other.write_text("/some_other_node:\n  ros__parameters:\n    speed: 3.0\n")
    n = start_node("--params-file", str(other))
    assert re.search(r"\[WARN\].*other.yaml: no section for node '/half_car'.*nothing taken from it", n.log()), n.log()
    assert n.terminate() == 0, n.log()
    # The controller takes a file made for the whole launch too.
    p = subprocess.run([str(SKYHOOK), "--ros-args", "--params-file", str(shared), "-r", "__node:=probe_only", "--",
                        "--bogus"], capture_output=True, text=True, timeout=STALL_S)
    assert p.returncode == 2 and "unexpected argument '--bogus'" in p.stderr, p.stderr


@pytest.mark.parametrize("text,found", [("", "an empty document"), ("- a\n- b\n", "a list"),
                                        ("just text\n", "a string")])
def test_a_bad_params_file_says_once_what_it_found_and_where_it_looked(tmp_path, text, found):
    (tmp_path / "p.yaml").write_text(text)
    p = subprocess.run([str(NODE_BIN), "--ros-args", "--params-file", "p.yaml"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=STALL_S)
    assert p.returncode == 2, p.stderr
    assert f"--params-file p.yaml (in {tmp_path}): found {found} where a parameter file has a map" in p.stderr, p.stderr
    assert p.stderr.count("map of node names") == 1, p.stderr


@pytest.mark.parametrize("exe", [NODE_BIN, SKYHOOK], ids=["half_car_node", "skyhook_controller"])
def test_help_and_version_answer_without_starting_a_node(ros, exe):
    import tomllib
    version = tomllib.loads((ROOT / "Cargo.toml").read_text())["package"]["version"]
    for flag in ["--version", "-V"]:
        p = subprocess.run([str(exe), flag], capture_output=True, text=True, timeout=STALL_S)
        assert p.returncode == 0 and p.stdout.strip() == f"{exe.name} {version}", (p.stdout, p.stderr)
    before = node_names(ros)
    p = subprocess.Popen([str(exe), "--help"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        out, err = p.communicate(timeout=STALL_S)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGINT)
        out, err = p.communicate()
        pytest.fail(f"{exe.name} --help did not return: it runs\n{err}")
    assert p.returncode == 0 and "Usage:" in out and "--ros-args" in out, (out, err)
    assert node_names(ros) == before


def test_package_xml_names_every_interface_package_the_node_speaks():
    from catkin_pkg.package import parse_package
    deps = {d.name for d in parse_package(ROOT / "package.xml").exec_depends}
    # The type names of every message the plant speaks (their one definition, src/interface/types.rs).
    spoken = set(re.findall(r'"([a-z][a-z0-9_]*)/(?:msg|srv)/[A-Z]\w*"', (ROOT / "src/interface/types.rs").read_text()))
    assert {"half_car_msgs", "diagnostic_msgs", "rosgraph_msgs"} <= spoken, spoken
    # And every package of ros2-interfaces-jazzy-serde the build enables (std_srvs' Trigger, the lifecycle
    # services: served through that crate's types, named by no string).
    import tomllib
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())
    spoken |= set(cargo["dependencies"]["ros2-interfaces-jazzy-serde"]["features"])
    assert spoken - deps == set(), sorted(spoken - deps)
