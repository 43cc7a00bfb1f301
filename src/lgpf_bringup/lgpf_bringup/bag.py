"""A run of the graph as a rosbag2 bag with MCAP storage (what `ros2 bag record -s mcap` writes).

Written with the `rosbags` library (its rosbag2 Writer: the .mcap file with ROS 2 message definitions,
and rosbag2's metadata.yaml, so `ros2 bag info/play`, Foxglove and any MCAP reader open it), read back
with `mcap-ros2-support` (another library: the MCAP file alone, messages decoded from the schemas the
file carries). rosbag2 itself is not installable from PyPI (no ros-jazzy-rosbag2-py wheel).

The messages are stored as the CDR bytes the subscriber received, in the order the recording process
took them (log times strictly increasing), so a reader that goes in log-time order sees them in the order
`lgpf-up` saw them: `lgpf-replay` then rebuilds exactly the trajectory `lgpf-up` scored.

One timeline: a graph on simulated time (the sim node publishes /clock, every other node uses_sim_time
and stamps its headers with it) is recorded with /clock, and each message's log time is the newest /clock
the recorder had received (as `ros2 bag record --use-sim-time` does; 0 before the first), so log times,
header stamps and /clock agree: `ros2 bag play --clock` and Foxglove put the run on one time axis. A
graph on wall time is recorded at wall time.
"""
from __future__ import annotations

import struct
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

STORAGE_FILE_SUFFIX = ".mcap"
META_PREFIX = "lgpf."


def swarm_topics(robots: int) -> dict[str, tuple[str, str]]:
    """topic -> (ROS type, QoS kind) of a run: the swarm topics and each robot's pose and command."""
    topics = {"/clock": ("rosgraph_msgs/msg/Clock", "reliable"),
              "/lgpf/prompt": ("std_msgs/msg/String", "reliable"),
              "/lgpf/goals": ("geometry_msgs/msg/PoseArray", "latched"),
              "/lgpf/completion": ("std_msgs/msg/Float32", "reliable"),
              "/lgpf/markers": ("visualization_msgs/msg/MarkerArray", "reliable"),
              "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", "reliable")}
    for i in range(robots):
        topics[f"/robot_{i}/pose"] = ("geometry_msgs/msg/PoseStamped", "best_effort")
        topics[f"/robot_{i}/velocity_offset"] = ("geometry_msgs/msg/TwistStamped", "best_effort")
    return topics


def _qos(kind: str):
    """The rosbags form of the topic's profile (lgpf_ros.qos), for the bag's offered_qos_profiles."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    from lgpf_ros.qos import PROFILES
    profile, zero = PROFILES[kind], QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, profile.depth,
               QosReliability.BEST_EFFORT if profile.reliability == ReliabilityPolicy.BEST_EFFORT
               else QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
               else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


class BagError(RuntimeError):
    """The bag cannot be written or read (the directory exists, no MCAP file in it, ...)."""


class RunBagWriter:
    """Opens DIR as a new rosbag2 bag (DIR must not exist, as for `ros2 bag record -o DIR`)."""

    def __init__(self, path: Path, topics: dict[str, tuple[str, str]], metadata: dict | None = None):
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path} exists; a bag is written into a new directory")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.writer = Writer(self.path, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
        typestore = get_typestore(Stores.ROS2_JAZZY)
        for key, value in (metadata or {}).items():
            self.writer.set_custom_data(META_PREFIX + key, str(value))
        self.writer.open()
        self.kinds = {topic: kind for topic, (_, kind) in topics.items()}
        self.connections = {topic: self.writer.add_connection(topic, msgtype, typestore=typestore,
                                                              offered_qos_profiles=[_qos(kind)])
                            for topic, (msgtype, kind) in topics.items()}
        self.last_ns = 0
        self.count = 0

    def write(self, topic: str, data: bytes, t_ns: int | None = None) -> None:
        """One message's CDR bytes on topic (one of the topics given), at t_ns (default: now)."""
        t = time.time_ns() if t_ns is None else int(t_ns)
        self.last_ns = t = max(t, self.last_ns + 1)
        self.writer.write(self.connections[topic], t, data)
        self.count += 1

    def close(self) -> None:
        self.writer.close()


# -------------------------------------------------------------------------------------------------
# reading
# -------------------------------------------------------------------------------------------------
@dataclass
class BagMessage:
    topic: str
    log_time_ns: int
    message: object
    """The decoded message (attributes named as the ROS message's fields)."""


def mcap_file(path: Path) -> Path:
    """The .mcap file of a bag directory (or path itself when it is the file)."""
    path = Path(path)
    if path.is_file() and path.suffix == STORAGE_FILE_SUFFIX:
        return path
    files = sorted(path.glob(f"*{STORAGE_FILE_SUFFIX}")) if path.is_dir() else []
    if not files:
        raise BagError(f"{path}: no {STORAGE_FILE_SUFFIX} file (a rosbag2 bag directory with MCAP storage)")
    if len(files) > 1:
        raise BagError(f"{path}: {len(files)} MCAP files; split bags are not supported")
    return files[0]


def read_messages(path: Path, topics=None) -> Iterator[BagMessage]:
    """Every message of the bag in log-time order, decoded by mcap-ros2-support."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(mcap_file(path), "rb") as f:
        try:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _, channel, message, decoded in reader.iter_decoded_messages(topics=topics, log_time_order=True):
                yield BagMessage(channel.topic, message.log_time, decoded)
        except (McapError, struct.error, EOFError, ValueError) as e:
            raise BagError(f"{path}: not a readable MCAP file: {e}") from None


def read_metadata(path: Path) -> dict:
    """The lgpf.* custom data of the bag's metadata.yaml ({} when there is none)."""
    import yaml
    meta = Path(path) / "metadata.yaml" if Path(path).is_dir() else Path(path).with_name("metadata.yaml")
    if not meta.is_file():
        return {}
    info = (yaml.safe_load(meta.read_text()) or {}).get("rosbag2_bagfile_information", {})
    return {k[len(META_PREFIX):]: v for k, v in (info.get("custom_data") or {}).items() if k.startswith(META_PREFIX)}


# -------------------------------------------------------------------------------------------------
# the ROS side: recording from a live node
# -------------------------------------------------------------------------------------------------
class GraphBagRecorder:
    """Writes what a node receives: tap(topic, msg) for the messages its own callbacks get (serialized
    again to CDR), and raw subscriptions of its own for the topics nobody in that node reads.
    sim_time: log times are the newest /clock received (the graph runs on simulated time), else wall time."""

    def __init__(self, writer: RunBagWriter, sim_time: bool = False):
        from rclpy.serialization import deserialize_message, serialize_message
        from rosgraph_msgs.msg import Clock
        self.writer, self.serialize, self.sim_time = writer, serialize_message, sim_time
        self.clock_ns = 0
        self._clock = lambda data: deserialize_message(data, Clock).clock
        self.tapped: set[str] = set()

    def _log_time(self) -> int | None:
        return self.clock_ns if self.sim_time else None   # None: RunBagWriter.write takes the wall time

    def tap(self, topic: str, msg) -> None:
        """msg: a message, or its bytes (a raw subscription's)."""
        self.tapped.add(topic)
        self.writer.write(topic, msg if isinstance(msg, bytes) else self.serialize(msg), self._log_time())

    def on_raw(self, topic: str, data: bytes) -> None:
        if topic == "/clock":
            t = self._clock(data)
            self.clock_ns = max(self.clock_ns, t.sec * 1_000_000_000 + t.nanosec)
        self.writer.write(topic, data, self._log_time())

    def subscribe_rest(self, node, tapped_topics) -> None:
        """Raw subscriptions on node for every topic of the writer not in tapped_topics."""
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Float32, String
        from visualization_msgs.msg import MarkerArray

        from lgpf_ros.qos import PROFILES, deeper

        types = {"rosgraph_msgs/msg/Clock": Clock, "std_msgs/msg/String": String, "std_msgs/msg/Float32": Float32, "geometry_msgs/msg/PoseArray":
                 PoseArray, "geometry_msgs/msg/PoseStamped": PoseStamped, "geometry_msgs/msg/TwistStamped":
                 TwistStamped, "visualization_msgs/msg/MarkerArray": MarkerArray,
                 "diagnostic_msgs/msg/DiagnosticArray": DiagnosticArray}
        for topic, connection in self.writer.connections.items():
            if topic in tapped_topics:
                continue
            profile = PROFILES[self.writer.kinds[topic]]
            qos = deeper(profile, max(10, profile.depth))
            node.create_subscription(types[connection.msgtype], topic,
                                     lambda data, topic=topic: self.on_raw(topic, data), qos, raw=True)
