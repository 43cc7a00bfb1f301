"""The life cycle every LGPF node executable shares: init, build, spin, destroy, shutdown.

A bad parameter is a start-up error: one readable fatal log line and exit status 2, never a
traceback or a crash at the first message.
"""
import rclpy
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def run_nodes(name, build, start_up_errors=(), args=None):
    """Builds the nodes with build() -> list of Node, spins them on one executor until Ctrl-C or
    shutdown, then destroys them. start_up_errors: further exception types that mean bad configuration."""
    rclpy.init(args=args)
    try:
        nodes = build()
    except (ValueError, InvalidParameterTypeException, *start_up_errors) as error:
        rclpy.logging.get_logger(name).fatal(f'cannot start: {error}')
        rclpy.try_shutdown()
        raise SystemExit(2)
    executor = SingleThreadedExecutor()
    for node in nodes:
        executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
