"""web_view: the live web view of a running LGPF graph (lgpf_sim.node.web_view) on http://127.0.0.1:<port>/.

Subscribes to lgpf/goals, robot_<i>/pose, lgpf/completion and diagnostics, and publishes the prompts typed
in the page on lgpf/prompt; every topic name is relative, so the view follows the graph's namespace.

    ros2 run lgpf_sim web_view --ros-args --params-file config/swarm.yaml -p port:=8080
"""
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float32, String

from lgpf_ros.node_params import Param, declare_parameters
from lgpf_ros.node_runner import run_nodes
from lgpf_sim.node.web_view import PromptRefused, WebViewServer, WebViewState

GOALS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
POSE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)


def parameter_table():
    positive = dict(low=0.0, low_open=True)
    return {
        "robots": Param(10, "K: robots robot_0 .. robot_<K-1> whose poses are drawn (config/swarm.yaml)", low=1),
        "half_width": Param(3.0, "arena half-width in world units (config/swarm.yaml)", **positive),
        "radius": Param(0.15, "robot radius R; robots closer than 2R are drawn colliding (config/swarm.yaml)",
                        **positive),
        "host": Param("127.0.0.1", "address the page is served on (loopback: only this machine can open it)"),
        "port": Param(8080, "TCP port of the page (0: any free port, logged at start)", low=0, high=65535),
        "push_period": Param(0.2, "seconds between the state updates pushed to each open page", **positive),
        "history_seconds": Param(600.0, "seconds of completion history the chart shows", **positive),
    }


class WebViewNode(Node):
    def __init__(self):
        super().__init__("web_view")
        p = declare_parameters(self, parameter_table(), None)
        self.state = WebViewState(p["robots"], p["half_width"], p["radius"], p["history_seconds"])
        self.prompt_pub = self.create_publisher(String, "lgpf/prompt", 10)
        self.create_subscription(PoseArray, "lgpf/goals", self.on_goals, GOALS_QOS)
        self.create_subscription(Float32, "lgpf/completion", lambda m: self.state.on_completion(m.data), 10)
        self.create_subscription(DiagnosticArray, "diagnostics", self.on_diagnostics, 50)
        for i in range(p["robots"]):
            self.create_subscription(PoseStamped, f"robot_{i}/pose",
                                     lambda m, i=i: self.state.on_pose(i, m.pose.position.x, m.pose.position.y),
                                     POSE_QOS)
        self.server = WebViewServer(self.state, self.publish_prompt, p["host"], p["port"], p["push_period"])
        port = self.server.start()   # OSError (port taken) ends the start with a readable message
        self.get_logger().info(f"live view on http://{p['host']}:{port}/")

    def on_goals(self, msg):
        self.state.on_goals([(q.position.x, q.position.y) for q in msg.poses])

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
    run_nodes("web_view", lambda: [WebViewNode()], start_up_errors=(OSError,), args=args)


if __name__ == "__main__":
    main()
