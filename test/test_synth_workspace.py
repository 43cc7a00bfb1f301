"""colcon build put every console entry point of all four packages where `ros2 run` looks:
install/<pkg>/lib/<pkg>/<executable>, found through ament_index_python."""
import ast
import os
import subprocess

import pytest

from conftest import REPO

PACKAGES = ("lgpf_pattern_synth", "lgpf_sim", "lgpf_policy", "lgpf_robot_bridge", "lgpf_bringup")


def console_scripts(package):
    """Executable names from the package's setup.py entry_points (read, not imported)."""
    tree = ast.parse(open(os.path.join(REPO, "src", package, "setup.py")).read())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == "console_scripts":
                    return [ast.literal_eval(e).split("=")[0].strip() for e in value.elts]
    return []


@pytest.fixture
def ament_env(monkeypatch):
    prefixes = [os.path.join(REPO, "install", p) for p in PACKAGES]
    missing = [p for p in prefixes if not os.path.isdir(p)]
    assert not missing, f"not built: {missing} — run ./scripts/setup_env.sh"
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join(prefixes))


@pytest.mark.parametrize("package", PACKAGES)
def test_every_executable_is_installed_where_ros2_run_looks(package, ament_env):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    prefix = get_package_prefix(package)
    assert os.path.realpath(prefix) == os.path.realpath(os.path.join(REPO, "install", package))
    assert os.path.exists(os.path.join(get_package_share_directory(package), "package.xml"))
    names = console_scripts(package)
    assert names, f"{package}/setup.py lists no console_scripts"
    for name in names:
        path = os.path.join(prefix, "lib", package, name)
        assert os.path.isfile(path) and os.access(path, os.X_OK), f"missing {path}"


def test_synth_executables_run(ament_env):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    lib = os.path.join(get_package_prefix("lgpf_pattern_synth"), "lib", "lgpf_pattern_synth")
    run = subprocess.run([os.path.join(lib, "lgpf-synth"), "a circle", "--robots", "6", "--json"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and '"goals"' in run.stdout, run.stderr
    share = get_package_share_directory("lgpf_bringup")   # every launch file and parameter file
    assert os.path.exists(os.path.join(share, "launch", "synth.launch.py"))
    config = os.path.join(share, "config")
    assert os.path.exists(os.path.join(config, "synth.yaml")) and os.path.exists(os.path.join(config, "swarm.yaml"))


def test_the_launch_file_starts_synth_node_with_the_parameter_file():
    # `launch`/`launch_ros` are not on PyPI, so the file is checked as source here; on a ROS host
    # `ros2 launch lgpf_bringup synth.launch.py` runs it.
    path = os.path.join(REPO, "src", "lgpf_bringup", "launch", "synth.launch.py")
    source = open(path).read()
    tree = ast.parse(source)
    functions = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    strings = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)}
    assert {"lgpf_pattern_synth", "synth_node", "synth.yaml", "swarm.yaml", "config_dir"} <= strings
    # the node parameters the launch file sets: its OVERRIDES tuple (the other arguments are the launch's own)
    overrides = next(n.value for n in ast.walk(tree) if isinstance(n, ast.Assign)
                     and any(isinstance(t, ast.Name) and t.id == "OVERRIDES" for t in n.targets))
    names = {e.value for e in overrides.elts}
    import yaml
    from lgpf_pattern_synth.synth_node import parameter_table
    declared = set(parameter_table())
    assert "robots" in names and names <= declared, f"launch overrides {names - declared} the synth node lacks"
    assert set(yaml.safe_load(open(os.path.join(REPO, "config", "synth.yaml")))["/**"]["ros__parameters"]) <= declared
