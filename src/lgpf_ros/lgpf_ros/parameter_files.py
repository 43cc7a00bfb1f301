"""Which parameter file each node reads, where the installed files are, and how one is read.

Every node is given the swarm file (the world every node shares) and its own file; each holds one `/**`
section. The files are installed with lgpf_bringup (share/lgpf_bringup/config); the root config/ of a
source checkout links to them. This module names the package by string and imports nothing above it.
"""
from __future__ import annotations

import os
from pathlib import Path

import yaml

CONFIG_PACKAGE = "lgpf_bringup"
SWARM_FILE = "swarm.yaml"
NODE_FILES = {"synth_node": "synth.yaml", "sim_node": "sim.yaml", "policy_node": "policy.yaml",
              "policy_container": "policy.yaml", "bridge_node": "bridge.yaml", "formation_node": "bridge.yaml",
              "pose_relay": "bridge.yaml", "web_view": "web.yaml"}


def read_parameters(path) -> dict:
    """The `/**` ros__parameters of a parameter file ({} when the file is absent)."""
    if not Path(path).is_file():
        return {}
    with open(path) as f:
        data = yaml.safe_load(f) or {}
    return dict((data.get("/**") or {}).get("ros__parameters") or {})


def installed_config_dir() -> str:
    """<share>/lgpf_bringup/config of the sourced workspace, '' where it is not installed."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        return ""
    try:
        path = os.path.join(get_package_share_directory(CONFIG_PACKAGE), "config")
    except (PackageNotFoundError, ValueError, LookupError):
        return ""
    return path if os.path.isdir(path) else ""
