"""The house's floors, read from the code's own imports (every import, at module level or inside a
function): no import cycle anywhere in src/, no package importing one it does not declare or one above
it, each package.xml naming exactly the LGPF packages and the ROS packages its code imports, and
lgpf_sim's layers (world, then safety, then node) importing only downwards."""
from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").is_file())
# ROS packages a package.xml must name when the code imports them (the Python libraries are named in
# setup.py's install_requires and requirements.txt)
ROS_PACKAGES = {"rclpy", "launch", "launch_ros", "ament_index_python", "rcl_interfaces", "std_msgs",
                "geometry_msgs", "diagnostic_msgs", "visualization_msgs", "rosgraph_msgs", "builtin_interfaces",
                "rosidl_runtime_py", "sensor_msgs", "nav_msgs", "tf2_ros"}
SIM_LAYERS = ("world", "safety", "node")   # lgpf_sim's floors, the ground first


def module_name(path: Path) -> str:
    """lgpf_sim.world.config for src/lgpf_sim/lgpf_sim/world/config.py; <pkg>.launch.<file> for a launch file."""
    package, *rest = path.relative_to(SRC).with_suffix("").parts
    rest = rest[1:] if rest and rest[0] == package else rest
    if rest and rest[-1] == "__init__":
        rest = rest[:-1]
    return ".".join([package, *rest])


def source_files() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(SRC.rglob("*.py")) if p.name != "setup.py"}


def imports_of(path: Path, module: str) -> set[str]:
    """Every module path this file imports, absolute, relative imports resolved."""
    tree = ast.parse(path.read_text(), str(path))
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base if is_package else base[:-1]
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            found.add(target)
            found.update(f"{target}.{alias.name}" for alias in node.names)   # from pkg import module
    return found


def module_graph() -> dict[str, set[str]]:
    files = source_files()
    graph = {}
    for module, path in files.items():
        targets = set()
        for name in imports_of(path, module):
            # the longest prefix that is one of our modules (from a.b import c: a.b.c or a.b)
            parts = name.split(".")
            for n in range(len(parts), 0, -1):
                if ".".join(parts[:n]) in files:
                    targets.add(".".join(parts[:n]))
                    break
        targets.discard(module)
        graph[module] = targets
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def declared(package: str) -> set[str]:
    root = ET.parse(SRC / package / "package.xml").getroot()
    return {e.text.strip() for tag in ("depend", "exec_depend", "build_depend") for e in root.iter(tag)}


def imported_packages(package: str) -> dict[str, set[str]]:
    """Top-level package -> the modules of `package` that import it."""
    out: dict[str, set[str]] = {}
    for module, path in source_files().items():
        if module.split(".")[0] != package:
            continue
        for name in imports_of(path, module):
            out.setdefault(name.split(".")[0], set()).add(module)
    return out


def test_there_are_six_packages_and_the_bringup_is_on_top():
    assert PACKAGES == ["lgpf_bringup", "lgpf_pattern_synth", "lgpf_policy", "lgpf_robot_bridge", "lgpf_ros",
                        "lgpf_sim"]
    for package in PACKAGES:
        assert "lgpf_bringup" not in declared(package) - {"lgpf_bringup"} or package == "lgpf_bringup"
    assert not {d for d in declared("lgpf_ros") if d.startswith("lgpf_")}, "lgpf_ros is the ground floor"


def test_no_import_cycle_in_src():
    found = cycles(module_graph())
    assert not found, "import cycles (each a set of modules that import each other):\n" + "\n".join(
        "  " + " <-> ".join(c) for c in found)


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_names_exactly_what_the_package_imports(package):
    used = imported_packages(package)
    lgpf_used = {p for p in used if p.startswith("lgpf_") and p != package}
    lgpf_declared = {d for d in declared(package) if d.startswith("lgpf_")}
    undeclared = {p: sorted(used[p]) for p in lgpf_used - lgpf_declared}
    assert not undeclared, f"{package} imports packages its package.xml does not name: {undeclared}"
    assert not lgpf_declared - lgpf_used, f"{package}/package.xml names packages it never imports: " \
                                          f"{sorted(lgpf_declared - lgpf_used)}"
    ros_undeclared = {p: sorted(used[p]) for p in (set(used) & ROS_PACKAGES) - declared(package)}
    assert not ros_undeclared, f"{package} imports ROS packages its package.xml does not name: {ros_undeclared}"


def test_package_dependencies_form_floors():
    """The declared LGPF dependencies are acyclic, so every package stands above all it imports."""
    deps = {p: {d for d in declared(p) if d.startswith("lgpf_")} for p in PACKAGES}
    assert not cycles(deps), f"package.xml dependencies in a loop: {cycles(deps)}"


def test_lgpf_sim_layers_import_only_downwards():
    graph = module_graph()
    upward = []
    for module, targets in graph.items():
        parts = module.split(".")
        if parts[0] != "lgpf_sim" or len(parts) < 2 or parts[1] not in SIM_LAYERS:
            continue
        floor = SIM_LAYERS.index(parts[1])
        for target in targets:
            t = target.split(".")
            if t[0] == "lgpf_sim" and len(t) > 1 and t[1] in SIM_LAYERS and SIM_LAYERS.index(t[1]) > floor:
                upward.append(f"{module} -> {target}")
    assert not upward, "imports from a lower lgpf_sim layer to a higher one: " + ", ".join(sorted(upward))


def test_the_checks_see_a_cycle_and_an_upward_import(tmp_path):
    """The readers above find what they look for (a test that cannot fail checks nothing)."""
    graph = {"a.x": {"a.y"}, "a.y": {"a.z"}, "a.z": {"a.x"}, "a.w": {"a.x"}}
    assert cycles(graph) == [["a.x", "a.y", "a.z"]]
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from .sibling import thing\n    import lgpf_bringup.graph\n")
    assert imports_of(f, "lgpf_sim.world.m") >= {"lgpf_sim.world.sibling", "lgpf_sim.world.sibling.thing",
                                                 "lgpf_bringup.graph"}
