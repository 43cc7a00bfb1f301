"""Shared test set-up: DDS stays on this machine, every test run gets its own domain id,
and processes started by tests are killed by process group."""
import itertools
import os
import signal
import subprocess
import sys
import time

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_PYTHON_CHECK_FIELDS"] = "1"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
if os.environ.get("VIRTUAL_ENV") and not os.environ.get("AMENT_PREFIX_PATH"):
    os.environ["AMENT_PREFIX_PATH"] = os.environ["VIRTUAL_ENV"]
_BASE_DOMAIN = 1 + os.getpid() % 45
os.environ["ROS_DOMAIN_ID"] = str(_BASE_DOMAIN)
_domains = itertools.count()

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def ros_domain(monkeypatch):
    """A domain id of this test's own (in os.environ, so child processes inherit it)."""
    domain = 46 + (_BASE_DOMAIN + next(_domains)) % 55
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    return domain


class ProcessGroup:
    """Starts commands in their own process groups and kills every group on close."""

    def __init__(self, log_dir):
        self.log_dir = log_dir
        self.procs = []

    def start(self, cmd, name=None, env=None):
        name = name or os.path.basename(cmd[0])
        log = open(os.path.join(self.log_dir, f"{name}-{len(self.procs)}.log"), "w")
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                                env={**os.environ, **(env or {})}, cwd=REPO)
        proc.log_path = log.name
        self.procs.append(proc)
        return proc

    def stop(self, proc, sig=signal.SIGINT, timeout=10.0):
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, sig)
                proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=5)
            except ProcessLookupError:
                pass

    def log(self, proc):
        with open(proc.log_path) as f:
            return f.read()

    def close(self):
        for proc in self.procs:
            self.stop(proc)


@pytest.fixture
def processes(tmp_path):
    group = ProcessGroup(str(tmp_path))
    yield group
    group.close()


def wait_for(condition, timeout=30.0, interval=0.05, message="condition"):
    """Polls condition() until it is truthy; fails the test after timeout seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(interval)
    pytest.fail(f"timed out after {timeout:.0f} s waiting for {message}")


PYTHON = sys.executable
