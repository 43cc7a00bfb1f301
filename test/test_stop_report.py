"""A node that hangs while it stops says where: StopSignals, once a stop signal came, has faulthandler dump every
thread's stack to stderr after STOP_REPORT_AFTER s (lgpf_ros.node_runner), before ros2 launch's SIGKILL; a stop
that finishes in time cancels the dump. The hang is a child process that never stops. And the signal handler itself
takes no lock, so a signal that lands while the one before it is being recorded cannot hang the node."""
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



HANDLER_CHILD = """
import signal, threading
from lgpf_ros import node_runner
stop = node_runner.StopSignals()
with stop._lock:                     # the stop being recorded (by the watcher, or by a signal before this one)
    done = threading.Event()
    def handle():
        stop._handle(signal.SIGINT, None)   # what the interpreter runs in the main thread between two bytecodes
        done.set()
    threading.Thread(target=handle, daemon=True).start()
    print("returned" if done.wait(2.0) else "blocked", flush=True)
"""


def test_the_signal_handler_takes_no_lock():
    # a Python signal handler runs in the main thread between any two bytecodes, so also inside the recording of
    # the signal before it: one that waited there for the recording's lock hung the node for good (CI38's bridge
    # and sim node, killed by ros2 launch 10 s after Ctrl-C; the stack dump showed _handle nested in _record)
    out = subprocess.run([sys.executable, "-c", HANDLER_CHILD], capture_output=True, text=True, timeout=30)
    assert out.stdout.strip() == "returned", (out.stdout, out.stderr)
