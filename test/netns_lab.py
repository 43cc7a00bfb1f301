"""Hosts on one machine for multi-host tests and benchmarks (no tests here): one network namespace per
host, each linked by a veth pair to a bridge that lives in a namespace of its own (the "switch"), with
private addresses inside those namespaces only (../shared/netns/README.md). Nothing is attached to the
machine's own interfaces: NetnsLab.check_isolated() verifies it and the lab refuses to run otherwise.
Link faults: random loss (iptables statistic DROP inside a host's namespace), link cuts (ip link down).

Needs root (CAP_NET_ADMIN); NetnsLab.unavailable() says why not where it cannot run.
"""
from __future__ import annotations

import ipaddress
import os
import shutil
import signal
import subprocess
import time

SUBNET = ipaddress.ip_network("10.77.0.0/24")
HOST_IFACE = "e0"      # every host's end of its veth pair, inside the host's namespace


def _ip(*args, check=True, namespace=None):
    cmd = ["ip", *(["netns", "exec", namespace, "ip"] if namespace else []), *args]
    return subprocess.run(cmd, check=check, capture_output=True, text=True, timeout=30)


def _run(namespace, *cmd, check=True):
    return subprocess.run(["ip", "netns", "exec", namespace, *cmd], check=check, capture_output=True, text=True,
                          timeout=30)


class NetnsLab:
    """hosts: names of the hosts ('base', 'robot_0', ...); each gets a namespace <tag>-<host> and the
    address SUBNET[index + 1]. Use as a context manager: everything is deleted on exit, also on failure."""

    def __init__(self, hosts: list[str], tag: str | None = None):
        self.tag = tag or f"lg{os.getpid() % 100000}"
        self.hosts = list(hosts)
        self.switch = f"{self.tag}-sw"
        self.namespaces = {h: f"{self.tag}-{h.replace('_', '')}" for h in self.hosts}
        # veth names (<= 15 chars) on the switch side, unique to this lab
        self.ports = {h: f"v{self.tag[2:]}x{n}" for n, h in enumerate(self.hosts)}
        self.addresses = {h: str(SUBNET[n + 1]) for n, h in enumerate(self.hosts)}
        self.created: list[str] = []
        self.procs: list[subprocess.Popen] = []

    # ---- can it run here ----------------------------------------------------------------------
    @staticmethod
    def unavailable() -> str:
        """'' where namespaces can be made here, else why not (a skip reason)."""
        if shutil.which("ip") is None:
            return "iproute2 ('ip') is not installed"
        if os.geteuid() != 0:
            return "network namespaces need root (CAP_NET_ADMIN)"
        probe = f"lgprobe{os.getpid() % 100000}"
        made = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
        if made.returncode != 0:
            return f"cannot create a network namespace: {made.stderr.strip()}"
        subprocess.run(["ip", "netns", "del", probe], capture_output=True)
        return ""

    @staticmethod
    def loss_unavailable() -> str:
        """'' where iptables can drop packets at random, else why not."""
        if shutil.which("iptables") is None:
            return "iptables is not installed (apt-get install iptables)"
        return ""

    # ---- build and tear down ------------------------------------------------------------------
    def __enter__(self):
        try:
            self.create()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc):
        self.close()

    def _add_namespace(self, name):
        _ip("netns", "add", name)
        self.created.append(name)
        _ip("link", "set", "lo", "up", namespace=name)

    def create(self) -> None:
        existing = set(_ip("netns", "list").stdout.split())
        clash = [n for n in [self.switch, *self.namespaces.values()] if n in existing]
        if clash:
            raise RuntimeError(f"network namespaces {clash} exist already: another lab with tag {self.tag}?")
        self._add_namespace(self.switch)
        _ip("link", "add", "br0", "type", "bridge", namespace=self.switch)
        _ip("link", "set", "br0", "up", namespace=self.switch)
        for host in self.hosts:
            ns, port = self.namespaces[host], self.ports[host]
            self._add_namespace(ns)
            # created inside the host's namespace, its peer moved at once to the switch: neither end is
            # ever in the machine's own namespace
            _ip("link", "add", HOST_IFACE, "type", "veth", "peer", "name", port, "netns", self.switch, namespace=ns)
            _ip("link", "set", port, "master", "br0", namespace=self.switch)
            _ip("link", "set", port, "up", namespace=self.switch)
            _ip("addr", "add", f"{self.addresses[host]}/{SUBNET.prefixlen}", "dev", HOST_IFACE, namespace=ns)
            _ip("link", "set", HOST_IFACE, "up", namespace=ns)
            _ip("route", "add", "224.0.0.0/4", "dev", HOST_IFACE, namespace=ns)   # DDS multicast on the link
        self.check_isolated()

    def check_isolated(self) -> None:
        """RuntimeError unless the lab is closed off from the machine: none of its links and none of
        its addresses in the machine's own namespace, each host namespace holding only lo and its veth
        end, the switch only lo, br0 and the hosts' ports."""
        root_links = _ip("-o", "link", "show").stdout
        root_addrs = _ip("-o", "addr", "show").stdout
        problems = [f"{p} is in the machine's own namespace" for p in self.ports.values() if f" {p}@" in root_links
                    or f" {p}:" in root_links]
        problems += [f"{a} is on one of the machine's own interfaces" for a in self.addresses.values()
                     if f" {a}/" in root_addrs]
        for host, ns in self.namespaces.items():
            links = sorted(line.split(":")[1].strip().split("@")[0]
                           for line in _ip("-o", "link", "show", namespace=ns).stdout.splitlines())
            if links != sorted(["lo", HOST_IFACE]):
                problems.append(f"host {host} ({ns}) has links {links}, not just lo and {HOST_IFACE}")
        links = sorted(line.split(":")[1].strip().split("@")[0]
                       for line in _ip("-o", "link", "show", namespace=self.switch).stdout.splitlines())
        if links != sorted(["lo", "br0", *self.ports.values()]):
            problems.append(f"the switch ({self.switch}) has links {links}")
        if problems:
            raise RuntimeError("refusing to run: the lab is not isolated from the machine: " + "; ".join(problems))

    def close(self) -> None:
        """Stops every process started in the lab (by process group) and deletes its namespaces."""
        self.stop_all(self.procs)
        for ns in reversed(self.created):
            subprocess.run(["ip", "netns", "pids", ns], capture_output=True)   # (nothing else may hold it)
            for pid in subprocess.run(["ip", "netns", "pids", ns], capture_output=True,
                                      text=True).stdout.split():
                try:
                    os.kill(int(pid), signal.SIGKILL)
                except (ProcessLookupError, ValueError):
                    pass
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        self.created = []

    # ---- processes ----------------------------------------------------------------------------
    def env(self) -> dict:
        """DDS across the lab's links only: SUBNET discovery (inside these namespaces: their only subnet is
        the lab's), UDPv4 only (shared memory could carry data between hosts past the links)."""
        return {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
                "ROS_STATIC_PEERS": ""}

    def start(self, host: str, argv: list[str], log_path, env: dict | None = None) -> subprocess.Popen:
        """argv inside host's namespace, in a process group of its own, output to log_path."""
        with open(log_path, "w") as log:
            proc = subprocess.Popen(["ip", "netns", "exec", self.namespaces[host], *argv], stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True,
                                    env={**os.environ, **self.env(), **(env or {})})
        proc.log_path = str(log_path)
        proc.host = host
        self.procs.append(proc)
        return proc

    @staticmethod
    def stop_all(procs, grace=10.0) -> None:
        """SIGINT to every process group at once, SIGKILL to what is left after grace seconds."""
        running = [p for p in procs if p.poll() is None]
        for proc in running:
            try:
                os.killpg(proc.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + grace
        for proc in running:
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        for proc in procs:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass

    @staticmethod
    def stop(proc, sig=signal.SIGINT, timeout=10.0) -> None:
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, sig)
                proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=5)
            except ProcessLookupError:
                pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)   # anything left in its group
        except (ProcessLookupError, PermissionError):
            pass

    # ---- link faults --------------------------------------------------------------------------
    def set_loss(self, host: str, probability: float) -> None:
        """Random loss of that fraction of the packets into and out of host (0 removes it)."""
        ns = self.namespaces[host]
        for chain in ("INPUT", "OUTPUT"):
            _run(ns, "iptables", "-F", chain)
            if probability > 0:
                _run(ns, "iptables", "-A", chain, "-i" if chain == "INPUT" else "-o", HOST_IFACE, "-m", "statistic",
                     "--mode", "random", "--probability", f"{probability:.4f}", "-j", "DROP")

    def packets_dropped(self, host: str) -> int:
        out = _run(self.namespaces[host], "iptables", "-L", "-v", "-n", "-x").stdout
        return sum(int(line.split()[0]) for line in out.splitlines() if "DROP" in line and "statistic" in line)

    def cut(self, host: str) -> None:
        _ip("link", "set", HOST_IFACE, "down", namespace=self.namespaces[host])

    def restore(self, host: str) -> None:
        ns = self.namespaces[host]
        _ip("link", "set", HOST_IFACE, "up", namespace=ns)
        # a link brought down loses its routes: the multicast route comes back with it
        _ip("route", "replace", "224.0.0.0/4", "dev", HOST_IFACE, namespace=ns)


def wait_until(condition, timeout: float, interval: float = 0.1):
    """condition()'s first truthy value within timeout seconds, else None."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(interval)
