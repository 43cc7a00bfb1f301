"""web_view: the live web view of a running LGPF graph (lgpf_sim.node.web_view) on http://127.0.0.1:<port>/.

Subscribes to lgpf/goals, the robots' poses (each robot_<i>/pose or, with swarm_streams, the sim node's lgpf/poses:
every robot's in one message a step), lgpf/completion and diagnostics, and publishes the prompts typed
in the page on lgpf/prompt; every topic name is relative, so the view follows the graph's namespace.
Once its server accepts connections it logs "live view on URL" and says the URL on diagnostics
(status lgpf_web_view, value url), once a second.

    ros2 run lgpf_sim web_view --ros-args --params-file config/swarm.yaml --params-file config/web.yaml
"""
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Float32, String

from lgpf_ros import diagnostics
from lgpf_ros.node_params import Param, declare_parameters
from lgpf_ros.node_runner import EXECUTOR_PARAM, run_nodes
from lgpf_ros.qos import BEST_EFFORT, LATCHED, RELIABLE, deeper
from lgpf_sim.node.swarm_parameters import swarm_table
from lgpf_sim.node.wire import read_pose_array_xy, read_pose_xy
from lgpf_sim.node.web_view import (DEFAULT_PORT, PORT_TRIES, STATUS_NAME, PromptRefused, WebViewServer,
                                    WebViewState)


def parameter_table():
    """The robots and the arena drawn (the swarm's: config/swarm.yaml) and the page's own (config/web.yaml)."""
    positive = dict(low=0.0, low_open=True)
    return {
        **swarm_table("robots", "half_width", "radius"),
        "host": Param("127.0.0.1", "address the page is served on (loopback: only this machine can open it)"),
        "port": Param(DEFAULT_PORT, "TCP port of the page, or the first one tried (0: any free port); the "
                      "one taken is logged", low=0, high=65535),
        "port_tries": Param(PORT_TRIES, "ports tried from port on while they are taken (1: port alone); "
                            "a second swarm's view takes the next free one", low=1, high=1000),
        "push_period": Param(0.2, "seconds between the state updates pushed to each open page", **positive),
        "history_seconds": Param(600.0, "seconds of completion history the chart shows", **positive),
        "executor": EXECUTOR_PARAM,
        "swarm_streams": Param(False, "read every robot's pose from the sim node's lgpf/poses (one message a step) "
                                      "instead of the K robot_<i>/pose topics; the simulated graph sets it "
                                      "(lgpf_bringup.graph), a deployed base's tracker publishes the robot topics"),
    }


class WebViewNode(Node):
    def __init__(self):
        super().__init__("web_view")
        self.parameters = p = declare_parameters(self, parameter_table(), None)
        self.state = WebViewState(p["robots"], p["half_width"], p["radius"], p["history_seconds"])
        self.prompt_pub = self.create_publisher(String, "lgpf/prompt", RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", RELIABLE)
        self.create_subscription(PoseArray, "lgpf/goals", self.on_goals, LATCHED)
        self.create_subscription(Float32, "lgpf/completion", lambda m: self.state.on_completion(m.data), RELIABLE)
        self.create_subscription(DiagnosticArray, "diagnostics", self.on_diagnostics,
                                 deeper(RELIABLE, 50))   # every node reports there
        # serialized: the positions read from the bytes (lgpf_sim.node.wire)
        if p["swarm_streams"]:   # one message a step, not K pose topics with a second reader each
            self.create_subscription(PoseArray, "lgpf/poses", self.on_poses, BEST_EFFORT, raw=True)
        else:
            for i in range(p["robots"]):
                self.create_subscription(PoseStamped, f"robot_{i}/pose",
                                         lambda data, i=i: self.state.on_pose(i, *read_pose_xy(data)),
                                         BEST_EFFORT, raw=True)
        self.server = WebViewServer(self.state, self.publish_prompt, p["host"], p["port"], p["push_period"],
                                    p["port_tries"])
        port = self.server.start()   # OSError (every port taken) ends the start, naming who holds them
        self.url = f"http://{p['host']}:{port}/"
        for passed in self.server.taken:
            self.get_logger().info(f"{passed}: the next port is tried")
        self.get_logger().info(f"live view on {self.url}")
        self.publish_status()
        self.create_timer(1.0, self.publish_status, clock=Clock(clock_type=ClockType.STEADY_TIME))   # also on sim time

    def publish_status(self):
        status = diagnostics.status(STATUS_NAME, diagnostics.OK, f"serving {self.url}", {"url": self.url})
        self.diag_pub.publish(diagnostics.diagnostic_array(self, [status]))

    def on_poses(self, data: bytes):
        _, xy = read_pose_array_xy(data)
        self.state.on_poses(xy)

    def on_goals(self, msg):
        self.state.on_goals([(q.position.x, q.position.y) for q in msg.poses],
                            f"{msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}")

    def on_diagnostics(self, msg):
        for s in msg.status:
            level = s.level[0] if isinstance(s.level, bytes) else int(s.level)   # a ROS byte field
            self.state.on_status(s.name, level, s.message, {kv.key: kv.value for kv in s.values})

    def publish_prompt(self, text):
        if self.prompt_pub.get_subscription_count() == 0:
            raise PromptRefused("no node subscribes to lgpf/prompt: is the synth node running (in this "
                                "namespace and ROS_DOMAIN_ID)?")
        self.get_logger().info(f"prompt from the page: {text[:200]!r}")
        self.prompt_pub.publish(String(data=text))

    def destroy_node(self):
        self.server.stop()
        return super().destroy_node()


def main(args=None):
    run_nodes("web_view", lambda: [WebViewNode()], start_up_errors=(OSError,), args=args,
              executor=lambda nodes: nodes[0].parameters["executor"])


if __name__ == "__main__":
    main()
