"""synth_node: /lgpf/prompt (std_msgs/String) -> /lgpf/goals (geometry_msgs/PoseArray, frame
world, transient local) and /diagnostics; steps through chained shapes on /lgpf/completion."""
import threading
from concurrent.futures import ThreadPoolExecutor

import rclpy
import rclpy.executors
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose, PoseArray
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float32, String

from .chain import ChainSequencer
from .config import SynthConfig
from .errors import SynthesisError
from .synthesis import split_chain, synthesize_chain

GOALS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
STATUS_NAME = "lgpf_pattern_synth: synth_node"

# name -> default; every one is a ROS parameter (config/synth.yaml) and most a SynthConfig field.
_DEFAULTS = SynthConfig()
PARAMETERS = {
    "backend": _DEFAULTS.backend,
    "base_url": _DEFAULTS.base_url,
    "model": _DEFAULTS.model,
    "api_key_env": _DEFAULTS.api_key_env,
    "temperature": _DEFAULTS.temperature,
    "timeout": _DEFAULTS.timeout,
    "structured": _DEFAULTS.structured,
    "llm_mode": _DEFAULTS.llm_mode,
    "max_tokens": 0,          # 0: the server's default (a ROS parameter cannot be None)
    "robots": _DEFAULTS.robots,
    "half_width": _DEFAULTS.half_width,
    "radius": _DEFAULTS.radius,
    "completion_threshold": 0.95,
    "hold_time": 1.0,
}


class SynthNode(Node):
    def __init__(self):
        super().__init__("synth_node")
        # Dynamic typing: "temperature: 0" or "-p half_width:=5" must not kill the node over int
        # vs float; config() converts, and SynthConfig rejects what makes no sense.
        for name, default in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(dynamic_typing=True))
        self.goals_pub = self.create_publisher(PoseArray, "/lgpf/goals", GOALS_QOS)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(String, "/lgpf/prompt", self.on_prompt, 10)
        self.create_subscription(Float32, "/lgpf/completion", self.on_completion, 10)
        self.create_timer(1.0, self.publish_status)
        # LLM calls take seconds: they run on this worker, never on the executor's thread.
        self.worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="synth")
        self.lock = threading.Lock()
        self.request_id = 0
        self.sequencer = ChainSequencer()
        self.level, self.message, self.extra = DiagnosticStatus.OK, "waiting for a prompt on /lgpf/prompt", {}

    def config(self):
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        return SynthConfig(robots=int(p["robots"]), half_width=float(p["half_width"]),
                           radius=float(p["radius"]), backend=p["backend"], base_url=p["base_url"],
                           model=p["model"], api_key_env=p["api_key_env"],
                           temperature=float(p["temperature"]), timeout=float(p["timeout"]),
                           structured=p["structured"], llm_mode=p["llm_mode"],
                           max_tokens=int(p["max_tokens"]) or None)

    def now(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def on_prompt(self, msg):
        with self.lock:
            self.request_id += 1
            request = self.request_id
        self.set_status(DiagnosticStatus.OK, f"synthesizing {msg.data!r}", {"prompt": msg.data})
        self.worker.submit(self.synthesize, msg.data, request)

    def synthesize(self, prompt, request):
        try:
            cfg = self.config()
            goal_sets = synthesize_chain(prompt, cfg)
        except (SynthesisError, ValueError) as exc:
            # The last valid goals stay published (transient local): robots never see a broken set.
            self.set_status(DiagnosticStatus.ERROR, f"{type(exc).__name__}: {exc}",
                            {"prompt": prompt, "error": type(exc).__name__})
            self.get_logger().error(f"synthesis failed for {prompt!r}: {exc}")
            return
        except Exception as exc:  # a bug must not kill the worker silently
            self.set_status(DiagnosticStatus.ERROR, f"internal error: {exc!r}", {"prompt": prompt})
            self.get_logger().error(f"internal error for {prompt!r}: {exc!r}")
            return
        with self.lock:
            if request != self.request_id:
                return  # a newer prompt arrived meanwhile; its result wins
            goals = self.sequencer.start(goal_sets, split_chain(prompt), self.now())
        self.publish_goals(goals)
        self.set_status(DiagnosticStatus.OK, self.shape_message(),
                        {"prompt": prompt, "backend": cfg.backend, "robots": str(cfg.robots)})

    def shape_message(self):
        s = self.sequencer
        return f"publishing shape {s.index + 1}/{len(s.goal_sets)}: {s.prompts[s.index]!r}"

    def on_completion(self, msg):
        self.sequencer.threshold = float(self.get_parameter("completion_threshold").value)
        self.sequencer.hold_time = float(self.get_parameter("hold_time").value)
        with self.lock:
            goals = self.sequencer.on_completion(float(msg.data), self.now())
        if goals is not None:
            self.publish_goals(goals)
            self.set_status(DiagnosticStatus.OK, self.shape_message(), {})

    def publish_goals(self, goals):
        msg = PoseArray()
        msg.header.frame_id = "world"
        msg.header.stamp = self.get_clock().now().to_msg()
        for x, y in goals:
            pose = Pose()
            pose.position.x, pose.position.y = float(x), float(y)
            pose.orientation.w = 1.0
            msg.poses.append(pose)
        self.goals_pub.publish(msg)

    def set_status(self, level, message, extra):
        with self.lock:
            self.level, self.message, self.extra = level, message, dict(extra)
        self.publish_status()

    def publish_status(self):
        with self.lock:
            level, message, extra = self.level, self.message, dict(self.extra)
            s = self.sequencer
            extra.update({"shape": str(s.index + 1), "shapes": str(len(s.goal_sets))})
        status = DiagnosticStatus(level=level, name=STATUS_NAME, message=message, hardware_id="lgpf")
        status.values = [KeyValue(key=k, value=str(v)) for k, v in extra.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(array)

    def destroy_node(self):
        self.worker.shutdown(wait=False, cancel_futures=True)
        return super().destroy_node()


def main(args=None):
    rclpy.init(args=args)
    try:
        node = SynthNode()
        node.config()  # bad parameters fail here, at start-up, not at the first prompt
    except (ValueError, rclpy.exceptions.InvalidParameterTypeException) as exc:
        rclpy.logging.get_logger("synth_node").fatal(f"bad parameters: {exc}")
        rclpy.try_shutdown()
        raise SystemExit(2)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":
    main()
