"""The life cycle every LGPF node executable shares: init, build, spin, stop, destroy, shutdown.

A bad parameter is a start-up error: one readable fatal log line and exit status 2, never a
traceback or a crash at the first message. So is a --params-file that does not exist or that rcl
cannot parse.

SIGINT (Ctrl-C, `ros2 launch` stopping its processes) and SIGTERM stop a node cleanly, with exit
status 0 and no traceback. rclpy's own signal handlers are not installed: they shut the context down
from inside the signal, while a timer callback may be half-way through a publish ("publisher's
context is invalid", "failed to initialize wait set"), and they raise KeyboardInterrupt wherever
Python happens to be. Here a signal only asks the spin loop to stop (StopSignals): the callback that
runs finishes, no new one starts, and then, in this order, every timer is cancelled, the executor is
shut down, each node is destroyed (a node's destroy_node stops the threads it owns before its
publishers go) and only then the context is shut down. A second signal while stopping is ignored
(a Ctrl-C reaches a launched node twice: from the terminal and from the launch); `ros2 launch`
escalates to SIGKILL if a node ever hangs there; a stop still under way STOP_REPORT_AFTER s after the
signal prints every thread's stack to stderr before that (faulthandler), so such a hang says where it is. Once the
nodes are gone the stop signals are ignored for the rest of the exit (StopSignals.ignore_from_now).
"""
import faulthandler
import os
import signal
import sys
import threading

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import ExternalShutdownException, ShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from lgpf_ros.node_params import Param
from lgpf_ros.parameter_files import installed_config_dir

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
STOP_REPORT_AFTER = 7.5
"""s after a stop signal at which a node still stopping dumps its threads' stacks: before ros2 launch's SIGKILL
(its sigterm_timeout and sigkill_timeout, 5 s each: SIGTERM at 5 s, which a stopping node ignores, SIGKILL at
10 s), after any stop that is only slow."""


class StopSignals:
    """SIGINT and SIGTERM recorded as a stop request instead of raising or killing.

    The signal goes to a wakeup fd (signal.set_wakeup_fd, written by the interpreter's C handler), whose
    reader thread records it and calls the on_stop callback at once (the runner's: trigger a guard
    condition that wakes the executor), also while the main thread is blocked in rcl's wait. The Python
    handler itself does nothing: it runs in the main thread between any two bytecodes, and so inside
    its own recording too, where a second signal (a launched node gets Ctrl-C from the terminal and from
    the launch at once) waited for the lock its first one held, for good. Install from the main thread;
    the handlers stay for the life of the process (a signal in the interpreter's own teardown is ignored
    as well)."""

    def __init__(self, signals=STOP_SIGNALS):
        self.signal = None            # the first stop signal received
        self._lock = threading.Lock()
        self._on_stop = None
        self._read_fd, write_fd = os.pipe()
        os.set_blocking(write_fd, False)
        self._write_fd = write_fd
        signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
        for signum in signals:
            signal.signal(signum, self._handle)
        threading.Thread(target=self._watch, name="stop-signals", daemon=True).start()

    @property
    def requested(self) -> bool:
        return self.signal is not None

    def on_stop(self, callback) -> None:
        """callback() is called (from the watcher thread) when a stop signal arrives; None removes it.
        Called at once when the stop was requested already."""
        with self._lock:
            self._on_stop = callback
            requested = self.requested
        if callback is not None and requested:
            callback()

    def ignore_from_now(self) -> None:
        """SIG_IGN for the stop signals, for the rest of the process's exit. Python's finalization resets a
        signal handled in Python to SIG_DFL (not an ignored one), and a Ctrl-C reaches a launched node
        twice: the second one, landing in the interpreter's teardown, would kill it (exit -2)."""
        for signum in STOP_SIGNALS:
            signal.signal(signum, signal.SIG_IGN)

    def _handle(self, signum, frame):
        pass   # recorded by the wakeup fd's reader (the class docstring)

    def _record(self, signum):
        with self._lock:
            if signum not in STOP_SIGNALS:
                return
            if self.signal is None:
                self.signal = signum
                faulthandler.dump_traceback_later(STOP_REPORT_AFTER, exit=False)   # cancelled once stopped
            callback = self._on_stop
        if callback is not None:
            callback()

    def _watch(self):
        while True:
            try:
                data = os.read(self._read_fd, 64)
            except OSError:
                return
            if not data:
                return
            for signum in data:
                self._record(signum)


def run_nodes(name, build, start_up_errors=(), args=None, executor="single_threaded", after_turn=None):
    """Builds the nodes with build() -> list of Node, spins them on one executor (make_executor(executor))
    until SIGINT, SIGTERM or an rclpy shutdown, then stops them in order (the module docstring).
    executor: an EXECUTORS name, or a function of the built nodes that returns one (a node parameter's).
    start_up_errors: further exception types that mean bad configuration. after_turn(nodes), when given,
    runs after every executor turn and returns whether it holds work that waits for the callbacks ready
    now (then the next turn does not block: it runs one that is ready, or none)."""
    stop = StopSignals()   # before init: a Ctrl-C while the nodes are being built stops them once built
    log = rclpy.logging.get_logger(name)
    argv = sys.argv if args is None else args
    missing = missing_params_files(argv)
    if missing:
        log.fatal(f"cannot start: {missing}")
        raise SystemExit(2)
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as error:   # a parameter file rcl cannot parse, a bad --ros-args
        log.fatal(f"cannot start: {' '.join(str(error).split())}")
        raise SystemExit(2)
    try:
        nodes = build()
    except (ValueError, InvalidParameterTypeException, *start_up_errors) as error:
        log.fatal(f'cannot start: {error}')
        rclpy.try_shutdown()
        raise SystemExit(2)
    executor = make_executor(executor(nodes) if callable(executor) else executor)
    for node in nodes:
        executor.add_node(node)
    idle = turn_timeout(executor)
    # a stop request ends a waiting turn: a guard condition's callback (the executor's own wake() only
    # rebuilds its wait set and waits on); the EventsExecutor holds none, its turns end within EVENTS_TURN
    wake = nodes[0].create_guard_condition(lambda: None) if nodes and idle is None else None
    if wake is not None:
        stop.on_stop(wake.trigger)
    busy = False
    # without after_turn the EventsExecutor runs a whole turn's events in C++ (a future that never completes, up
    # to EVENTS_TURN), not one spin_once call from Python per event: at K = 1000 the sim node takes 10,000
    # offsets a second
    in_cpp = after_turn is None and idle is not None
    turn = Future() if in_cpp else None
    try:
        while not stop.requested and rclpy.ok():
            if in_cpp:
                executor.spin_until_future_complete(turn, timeout_sec=idle)
                continue
            executor.spin_once(timeout_sec=0.0 if busy else idle)
            busy = after_turn is not None and after_turn(nodes)
    except (ExternalShutdownException, ShutdownException):
        pass
    finally:
        stop.on_stop(None)
        for node in nodes:
            for timer in list(node.timers):
                timer.cancel()
        executor.shutdown(timeout_sec=5.0)
        if wake is not None:
            nodes[0].destroy_guard_condition(wake)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        stop.ignore_from_now()
        faulthandler.cancel_dump_traceback_later()


EXECUTORS = ("single_threaded", "events")
EXECUTOR_PARAM = Param("events", "the node's executor: events (rclpy's EventsExecutor: a callback per middleware event, "
                       "for the K robots' topics) or single_threaded (rclpy's SingleThreadedExecutor)", choices=EXECUTORS)
"""The 'executor' parameter of the nodes that watch every robot's topics (sim node, policy container, web view,
synth node): at K = 1000 a SingleThreadedExecutor rebuilds a wait set of thousands of entities every turn."""
EVENTS_TURN = 0.1
"""Seconds an idle turn of the EventsExecutor waits: on this build (rclpy 7.1) its wake() does not end a
waiting spin_once and spin_once(None) never returns nor runs a callback, so a stop request is seen within
this time."""


def make_executor(kind: str = "single_threaded"):
    """The executor a node executable spins on: rclpy's SingleThreadedExecutor, or 'events', rclpy's
    EventsExecutor (rclpy.experimental), which runs each callback from its middleware event instead of
    rebuilding a wait set of every entity per turn: for the processes with thousands of topics (the sim
    node, the policy container). The EventsExecutor holds no guard conditions."""
    if kind == "events":
        from rclpy.experimental.events_executor import EventsExecutor
        return EventsExecutor()
    if kind != "single_threaded":
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {kind!r}")
    return SingleThreadedExecutor()


def turn_timeout(executor) -> float | None:
    """How long an idle turn of executor waits for work: until there is some (or wake()) for the
    SingleThreadedExecutor, EVENTS_TURN for the EventsExecutor."""
    return None if isinstance(executor, SingleThreadedExecutor) else EVENTS_TURN


def missing_params_files(argv) -> str:
    """'' when every --params-file after --ros-args names a file; else what is missing and where the
    workspace's parameter files are (rcl would only say 'Couldn't parse params file')."""
    argv = list(argv or [])
    missing = []
    ros_args = False
    for i, arg in enumerate(argv):
        if arg == "--ros-args":
            ros_args = True
        elif arg == "--":
            ros_args = False
        elif ros_args and arg == "--params-file" and i + 1 < len(argv) and not os.path.isfile(argv[i + 1]):
            missing.append(argv[i + 1])
    if not missing:
        return ""
    names = ", ".join(missing)
    where = f"no such file {names!r}" if len(missing) == 1 else f"no such files: {names}"
    hint = "; a relative path is read from the current directory " + repr(os.getcwd())
    installed = installed_config_dir()
    if installed:
        hint += f"; the installed parameter files are in {installed}"
    return f"--params-file: {where}{hint}"
