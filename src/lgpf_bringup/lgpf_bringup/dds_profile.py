"""Which Fast DDS XML profile the simulated graph's processes load (ROS-free): the shipped large-swarm
profile (config/fastdds_large_swarm.xml: deep shared-memory ports, UDP on loopback only) from
LARGE_SWARM_ROBOTS robots on, only when the RMW is Fast DDS, discovery stays on this host (LOCALHOST)
and the user has named no profile of their own; else Fast DDS' defaults, or the user's profile, untouched.

The profile goes to the processes that take or send the whole swarm's topics (sim node, synth node,
policy container, bridge, web view, lgpf-up's monitor), not to a per-robot policy process: one robot's
node takes one observation a step, and a thousand 16 MB segments would only fill /dev/shm.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

LARGE_SWARM_FILE = "fastdds_large_swarm.xml"
LARGE_SWARM_ROBOTS = 150
"""From this many robots on the graph runs on the large-swarm profile: below the K at which lgpf-up on Fast
DDS' default shared-memory ports (512 messages; a full port drops what it cannot take) began to leave robots
without fresh commands (benchmarks/results/lgpf_up_k1000.txt)."""
PROFILE_VARIABLES = ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE")
"""Fast DDS reads either (FASTRTPS_ for 2.x, FASTDDS_ from 2.13 and 3.x); the graph sets both."""
WORKING_DIRECTORY_PROFILES = ("DEFAULT_FASTDDS_PROFILES.xml", "DEFAULT_FASTRTPS_PROFILES.xml")
"""Fast DDS loads these from the working directory when no variable names a file: the user's too."""
FAST_DDS_RMWS = ("rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")
DEFAULT_RMW = "rmw_fastrtps_cpp"   # ROS 2 Jazzy's, when RMW_IMPLEMENTATION is unset


@dataclass(frozen=True)
class DdsProfile:
    """The graph's choice: `file` is the XML its swarm-wide processes are given (None: nothing set by
    the graph), `source` one of 'large swarm', 'defaults', 'user', 'other rmw', 'not local', and
    `reason` says why in words."""
    file: str | None
    source: str
    reason: str

    def environment(self) -> dict[str, str]:
        """The variables the graph sets on its swarm-wide processes ({} unless it chose the profile)."""
        if self.source != "large swarm":
            return {}
        return {name: str(self.file) for name in PROFILE_VARIABLES}

    def describe(self) -> str:
        """One phrase for lgpf-up's first line."""
        if self.source == "large swarm":
            return f"DDS: the large-swarm Fast DDS profile {self.file} ({self.reason})"
        if self.source == "user":
            return f"DDS: the user's Fast DDS profile {self.file} ({self.reason})"
        return f"DDS: {self.reason}"

    def as_json(self) -> dict:
        return {"file": self.file, "source": self.source, "reason": self.reason}


def shipped_profile(config_dir: str | Path) -> Path:
    """The large-swarm profile in config_dir (the package's config: installed share/lgpf_bringup/config
    or the source checkout's). FileNotFoundError when it is not there."""
    path = Path(config_dir) / LARGE_SWARM_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path}: the large-swarm Fast DDS profile is missing (re-run make setup)")
    return path.resolve()


def discovery_is_local(environ: Mapping[str, str]) -> bool:
    """True when rmw keeps discovery on this host: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (or, with the
    range unset, the deprecated ROS_LOCALHOST_ONLY=1), and no static peers or discovery server named."""
    if environ.get("ROS_STATIC_PEERS", "").strip() or environ.get("ROS_DISCOVERY_SERVER", "").strip():
        return False
    value = environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").strip().upper()
    if value:
        return value == "LOCALHOST"
    return environ.get("ROS_LOCALHOST_ONLY", "").strip() == "1"


def users_profile(environ: Mapping[str, str], cwd: str | Path) -> tuple[str, str] | None:
    """(file, where it was named) of a Fast DDS profile the user set up, else None."""
    for name in PROFILE_VARIABLES:
        if environ.get(name, "").strip():
            return environ[name], name
    for name in WORKING_DIRECTORY_PROFILES:
        if (Path(cwd) / name).is_file():
            return str(Path(cwd) / name), "in the working directory"
    return None


def choose(robots: int, config_dir: str | Path, environ: Mapping[str, str] | None = None,
           threshold: int | None = None, cwd: str | Path | None = None) -> DdsProfile:
    """The profile of a graph of `robots` robots started with `environ` (default os.environ) from `cwd`;
    threshold: robots from which the large-swarm profile is used (default LARGE_SWARM_ROBOTS)."""
    environ = os.environ if environ is None else environ
    threshold = LARGE_SWARM_ROBOTS if threshold is None else int(threshold)
    if threshold < 1:
        raise ValueError(f"the large-swarm threshold must be >= 1 robot, got {threshold}")
    rmw = environ.get("RMW_IMPLEMENTATION", "").strip() or DEFAULT_RMW
    if rmw not in FAST_DDS_RMWS:
        return DdsProfile(None, "other rmw", f"{rmw}'s own configuration (the large-swarm profile is Fast DDS')")
    user = users_profile(environ, os.getcwd() if cwd is None else cwd)
    if user is not None:
        return DdsProfile(user[0], "user", user[1])
    if robots < threshold:
        return DdsProfile(None, "defaults", f"Fast DDS defaults (K = {robots} < {threshold})")
    if not discovery_is_local(environ):
        return DdsProfile(None, "not local", f"Fast DDS defaults: discovery is not LOCALHOST, and the large-swarm "
                                             f"profile keeps UDP on loopback (K = {robots} >= {threshold})")
    return DdsProfile(str(shipped_profile(config_dir)), "large swarm", f"K = {robots} >= {threshold}")


def swarm_wide(executable: str) -> bool:
    """Whether a graph process of this executable takes or sends the whole swarm's topics (and so gets
    the profile): all but a per-robot policy node."""
    return executable != "policy_node"
