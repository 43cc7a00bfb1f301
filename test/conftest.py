"""Shared test set-up: DDS stays on this machine, every test session claims a block of ROS domain ids
that no other session on the machine holds (so concurrent runs cannot collide) and every ROS test gets
an id of its own from it, hypothesis runs derandomized, and processes started by tests are killed by
process group."""
import atexit
import errno
import fcntl
import itertools
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import pytest
from hypothesis import settings as hypothesis_settings
from hypothesis.configuration import set_hypothesis_home_dir

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["ROS_PYTHON_CHECK_FIELDS"] = "1"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
if os.environ.get("VIRTUAL_ENV") and not os.environ.get("AMENT_PREFIX_PATH"):
    os.environ["AMENT_PREFIX_PATH"] = os.environ["VIRTUAL_ENV"]

# ---- ROS domain ids ------------------------------------------------------------------------------
# Domains 1..100 (Fast DDS ports 7650..32400 + offsets: below Linux's ephemeral port range), in
# DOMAIN_BLOCKS blocks of DOMAIN_BLOCK_SIZE. A session claims the first free block with an exclusive,
# non-blocking flock on /tmp/lgpf-ros-domain-<block>.lock, held open until the process exits (the
# kernel drops the lock then: no stale locks). The block's first id is the session's ROS_DOMAIN_ID;
# the ros_domain fixture hands out the other ids in turn (one test at a time uses one; a test's
# processes are dead before its id comes round again).
DOMAIN_BLOCK_SIZE = 10
DOMAIN_BLOCKS = 10
DOMAIN_WAIT_S = float(os.environ.get("LGPF_TEST_DOMAIN_WAIT", "300"))
LOCK_DIR = "/tmp" if os.path.isdir("/tmp") else tempfile.gettempdir()   # machine-wide, not $TMPDIR
_domain_lock_fd = None   # kept open for the whole session: closing it would free the block


def _lock_path(block):
    return os.path.join(LOCK_DIR, f"lgpf-ros-domain-{block}.lock")


def _try_lock(block):
    """An fd holding block's lock, or None when another process holds it (or the file is not ours to use)."""
    path = _lock_path(block)
    try:
        try:
            fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)          # flock(LOCK_EX) needs no write access
        except FileNotFoundError:
            fd = os.open(path, os.O_RDONLY | os.O_CREAT | os.O_CLOEXEC, 0o666)
    except OSError:                    # e.g. another user's file under fs.protected_regular
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        os.close(fd)
        if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return None
        raise
    return fd


def _claim_domain_block():
    """The block this process holds; claimed once per process (conftest may be imported again)."""
    global _domain_lock_fd
    mine = os.environ.get("LGPF_TEST_DOMAIN_BLOCK", "")
    if mine.startswith(f"{os.getpid()}:"):
        return int(mine.split(":")[1])
    deadline = time.monotonic() + DOMAIN_WAIT_S
    while True:
        for block in range(DOMAIN_BLOCKS):
            fd = _try_lock(block)
            if fd is not None:
                _domain_lock_fd = fd
                os.environ["LGPF_TEST_DOMAIN_BLOCK"] = f"{os.getpid()}:{block}"
                return block
        if time.monotonic() > deadline:
            raise RuntimeError(f"all {DOMAIN_BLOCKS} ROS domain blocks ({_lock_path('*')}) are held by other "
                               f"test sessions on this machine; waited {DOMAIN_WAIT_S:.0f} s")
        time.sleep(1.0)


DOMAIN_BLOCK = _claim_domain_block()
SESSION_DOMAIN = 1 + DOMAIN_BLOCK * DOMAIN_BLOCK_SIZE
TEST_DOMAINS = list(range(SESSION_DOMAIN + 1, SESSION_DOMAIN + DOMAIN_BLOCK_SIZE))
os.environ["ROS_DOMAIN_ID"] = str(SESSION_DOMAIN)
_domains = itertools.cycle(TEST_DOMAINS)

# ---- one temporary folder for the session, removed at exit ---------------------------------------
# TMPDIR (this process's tempfile and every child's) points into it, so what libraries write to the
# temporary folder on their own lands there too, not in /tmp for good: launch_ros writes a
# launch_params_* file for every node started with a parameter dict and never removes it, and
# stable-baselines3's logger makes an SB3-<time> folder on every learn() without a log folder.
# pytest's own tmp_path folders are made under it as well (it reads tempfile.gettempdir()).
SESSION_TMP = tempfile.mkdtemp(prefix="lgpf-test-")
os.environ["TMPDIR"] = SESSION_TMP
tempfile.tempdir = None                 # tempfile reads TMPDIR again on its next call
atexit.register(shutil.rmtree, SESSION_TMP, ignore_errors=True)


# ---- hypothesis: the same examples on every machine, every run -----------------------------------
# derandomize: examples come from a seed derived from each test, not fresh entropy; database None:
# no .hypothesis/ folder in the tree and nothing replayed from earlier runs. Per-test @settings that
# set only max_examples/deadline/... inherit these (settings() takes the loaded profile as parent,
# and this conftest is imported before any test module). `--hypothesis-profile lgpf-explore` (or
# HYPOTHESIS_PROFILE=lgpf-explore) searches with fresh randomness instead.
# Hypothesis also keeps caches (constants, unicode data) under ./.hypothesis whatever the database:
# they go to a temporary folder of this session's instead, removed at exit.
_HYPOTHESIS_HOME = tempfile.mkdtemp(prefix="lgpf-hypothesis-", dir=SESSION_TMP)
set_hypothesis_home_dir(_HYPOTHESIS_HOME)
os.environ["HYPOTHESIS_STORAGE_DIRECTORY"] = _HYPOTHESIS_HOME      # and for child processes
hypothesis_settings.register_profile("lgpf", derandomize=True, database=None, deadline=None, print_blob=True)
hypothesis_settings.register_profile("lgpf-explore", derandomize=False, database=None, deadline=None,
                                     print_blob=True)
hypothesis_settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "lgpf"))


def pytest_runtest_setup(item):
    """A hypothesis test whose own settings undo the profile (derandomize off, a database) fails."""
    own = getattr(getattr(item, "obj", None), "_hypothesis_internal_use_settings", None)
    if own is not None and hypothesis_settings.default.derandomize and (not own.derandomize or own.database):
        pytest.fail(f"{item.nodeid}: its hypothesis settings turn derandomize off or set a database "
                    f"(derandomize={own.derandomize}, database={own.database!r}); the suite must be deterministic",
                    pytrace=False)


REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def ros_domain(monkeypatch):
    """A domain id of this test's own from the session's block (in os.environ, so child processes
    inherit it)."""
    domain = next(_domains)
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    return domain


class ProcessGroup:
    """Starts commands in their own process groups and kills every group on close."""

    def __init__(self, log_dir):
        self.log_dir = log_dir
        self.procs = []

    def start(self, cmd, name=None, env=None):
        name = name or os.path.basename(cmd[0])
        with open(os.path.join(self.log_dir, f"{name}-{len(self.procs)}.log"), "w") as log:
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
        _end_group(proc.pid)

    def log(self, proc):
        with open(proc.log_path) as f:
            return f.read()

    def close(self):
        for proc in self.procs:
            self.stop(proc)


def _group_alive(pgid):
    try:
        os.killpg(pgid, 0)
        return True
    except (ProcessLookupError, PermissionError):
        return False


def _end_group(pgid, grace=3.0):
    """Children left in a process group whose leader is gone (they would keep talking on a domain id
    that a later test gets): SIGINT, then SIGKILL after grace seconds."""
    if not _group_alive(pgid):
        return
    os.killpg(pgid, signal.SIGINT)
    deadline = time.monotonic() + grace
    while _group_alive(pgid) and time.monotonic() < deadline:
        time.sleep(0.05)
    if _group_alive(pgid):
        try:
            os.killpg(pgid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.fixture
def processes(tmp_path):
    group = ProcessGroup(str(tmp_path))
    yield group
    group.close()


def interrupt(proc, timeout=30.0):
    """SIGINT to proc's process group (started with start_new_session), then its (stdout, stderr) once it exits; the
    group is killed if it is still running after timeout (communicate then raises TimeoutExpired)."""
    try:
        os.killpg(proc.pid, signal.SIGINT)
        return proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def wait_for(condition, timeout=30.0, interval=0.05, message="condition"):
    """Polls condition() until it is truthy; fails the test after timeout seconds."""
    deadline = time.monotonic() + timeout
    while True:
        expired = time.monotonic() >= deadline     # checked once more after the deadline, then fails
        value = condition()
        if value:
            return value
        if expired:
            break
        time.sleep(interval)
    pytest.fail(f"timed out after {timeout:.0f} s waiting for {message}")


PYTHON = sys.executable
