"""A node that hangs while it stops says where: StopSignals, once a stop signal came, has faulthandler dump every
thread's stack to stderr after STOP_REPORT_AFTER s (lgpf_ros.node_runner), before ros2 launch's SIGKILL; a stop
that finishes in time cancels the dump. The hang is a child process that never stops."""
import subprocess
import sys

from conftest import interrupt

CHILD = """
import faulthandler, os, sys, threading
from lgpf_ros import node_runner
node_runner.STOP_REPORT_AFTER = 0.5
stop = node_runner.StopSignals()
done = threading.Event()
print("ready", flush=True)
def wedged_in_teardown():
    done.wait()             # a stop that never finishes
while not stop.requested:    # the spin loop: a signal only asks it to stop
    done.wait(0.05)
if sys.argv[1] == "hang":
    threading.Timer(5.0, lambda: os._exit(3)).start()   # the test's own bound
    wedged_in_teardown()
else:
    faulthandler.cancel_dump_traceback_later()          # what run_nodes does once stopped
    threading.Event().wait(1.0)
    print("stopped", flush=True)
"""


def run_child(mode):
    proc = subprocess.Popen([sys.executable, "-c", CHILD, mode], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    ready = proc.stdout.readline().strip()
    out, err = interrupt(proc)
    assert ready == "ready", (ready, err)
    return proc.returncode, out, err


def test_a_stop_that_hangs_dumps_every_threads_stack():
    code, _, err = run_child("hang")
    assert code == 3
    assert "most recent call first" in err and "wedged_in_teardown" in err, err


def test_a_stop_that_finishes_dumps_nothing():
    code, out, err = run_child("finish")
    assert code == 0 and "stopped" in out
    assert "most recent call first" not in err, err
