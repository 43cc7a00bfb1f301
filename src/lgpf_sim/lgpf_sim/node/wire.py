"""The serialized (CDR, little-endian) form of the per-robot messages of the holonomic graph, built and read
with numpy for all K robots at once, for rclpy's serialized publish (publish(bytes)) and raw subscriptions
(create_subscription(..., raw=True)): the sim node's robot_<i>/observation (std_msgs/Float32MultiArray) and
robot_<i>/pose (geometry_msgs/PoseStamped), and the policies' robot_<i>/velocity_offset
(geometry_msgs/TwistStamped), and the poses as the web view reads them; every pose at once as the sim node's
lgpf/poses (geometry_msgs/PoseArray, for lgpf-up's monitor). The bytes are those rclpy.serialization.serialize_message writes for the same
message, but for the padding bytes (test_sim_node_wire); a message in any other encapsulation is read with
deserialize_message.

CDR (XCDR1, the ROS 2 default): a 4-byte encapsulation header, then each field in order, aligned to its own
size counted from the end of the header; a string is a uint32 length (its NUL included), its bytes and the NUL;
a sequence is a uint32 count and its elements.
"""
from __future__ import annotations

import struct

import numpy as np
from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float32MultiArray

CDR_LE = b"\x00\x01\x00\x00"
"""The encapsulation header of little-endian plain CDR."""


def _pad(n: int, align: int) -> int:
    return -n % align


def _string(text: str) -> bytes:
    """text as a CDR string: its uint32 length (the NUL included), its bytes, the NUL."""
    raw = text.encode() + b"\x00"
    return struct.pack("<I", len(raw)) + raw


def float32_multiarray_head(label: str, n: int) -> bytes:
    """Header and fields up to the data of a Float32MultiArray with one dimension (label, size n, stride n),
    data_offset 0 and n floats: the bytes before the n float32 values."""
    body = struct.pack("<I", 1) + _string(label)
    body += b"\x00" * _pad(len(body), 4)
    body += struct.pack("<III", n, n, 0) + struct.pack("<I", n)
    return CDR_LE + body


def observation_payloads(observations: np.ndarray, label: str) -> list[bytes]:
    """Row i of observations [K, D] as the serialized Float32MultiArray robot i receives (float32 values,
    one dimension labelled with the observation spec): one buffer built for all rows, then one slice each."""
    rows = np.ascontiguousarray(observations, dtype="<f4")
    k, d = rows.shape
    head = np.frombuffer(float32_multiarray_head(label, d), np.uint8)
    buf = np.empty((k, len(head) + 4 * d), np.uint8)
    buf[:, :len(head)] = head
    buf[:, len(head):] = rows.view(np.uint8).reshape(k, 4 * d)
    size = buf.shape[1]
    flat = buf.tobytes()
    return [flat[i * size:(i + 1) * size] for i in range(k)]


def read_float32_multiarray(data: bytes) -> tuple[str, np.ndarray]:
    """(label of the first dimension, or '' without one; the float32 data, a read-only view of data) of a
    serialized Float32MultiArray."""
    if data[:4] != CDR_LE:
        msg = deserialize_message(data, Float32MultiArray)
        return (msg.layout.dim[0].label if msg.layout.dim else ""), np.asarray(msg.data, np.float32)
    at = 4
    dims, = struct.unpack_from("<I", data, at)
    at += 4
    label = ""
    for j in range(dims):
        length, = struct.unpack_from("<I", data, at)
        if j == 0:
            label = data[at + 4:at + 3 + length].decode()
        at += 4 + length
        at += _pad(at - 4, 4) + 8                      # size, stride
    at += 4                                            # data_offset
    n, = struct.unpack_from("<I", data, at)
    at += 4
    return label, np.frombuffer(data, "<f4", n, at)


def _stamped_head(sec: int, nanosec: int, frame_id: str) -> bytes:
    """Header, std_msgs/Header and the padding that puts the next float64 on its 8-byte boundary."""
    body = struct.pack("<iI", sec, nanosec) + _string(frame_id)
    return CDR_LE + body + b"\x00" * _pad(len(body), 8)


def pose_payloads(sec: int, nanosec: int, frame_id: str, pos: np.ndarray, yaw: np.ndarray) -> list[bytes]:
    """Robot i's serialized PoseStamped: position (x, y, 0), orientation the yaw about z, stamped (sec,
    nanosec) in frame_id."""
    k = len(pos)
    values = np.zeros((k, 7), "<f8")
    values[:, :2] = pos
    half = 0.5 * np.asarray(yaw, float)
    values[:, 5], values[:, 6] = np.sin(half), np.cos(half)
    head = np.frombuffer(_stamped_head(sec, nanosec, frame_id), np.uint8)
    buf = np.empty((k, len(head) + 56), np.uint8)
    buf[:, :len(head)] = head
    buf[:, len(head):] = values.view(np.uint8).reshape(k, 56)
    size = buf.shape[1]
    flat = buf.tobytes()
    return [flat[i * size:(i + 1) * size] for i in range(k)]


def pose_array_payload(sec: int, nanosec: int, frame_id: str, pos: np.ndarray, yaw: np.ndarray) -> bytes:
    """Every robot's pose in one serialized geometry_msgs/PoseArray (the sim node's lgpf/poses): pose i is
    robot i's, position (x, y, 0) and the yaw about z, stamped (sec, nanosec) in frame_id."""
    k = len(pos)
    values = np.zeros((k, 7), "<f8")
    values[:, :2] = pos
    half = 0.5 * np.asarray(yaw, float)
    values[:, 5], values[:, 6] = np.sin(half), np.cos(half)
    body = struct.pack("<iI", sec, nanosec) + _string(frame_id)
    body += b"\x00" * _pad(len(body), 4) + struct.pack("<I", k)
    if k:   # the first float64 on its 8-byte boundary (none without a pose)
        body += b"\x00" * _pad(len(body), 8)
    return CDR_LE + body + values.tobytes()


def read_pose_array_xy(data: bytes) -> tuple[float, np.ndarray]:
    """(header stamp in s, [K, 2] positions x, y) of a serialized PoseArray."""
    if data[:4] != CDR_LE:
        msg = deserialize_message(data, PoseArray)
        return (msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec,
                np.array([(q.position.x, q.position.y) for q in msg.poses], float).reshape(-1, 2))
    sec, nanosec = struct.unpack_from("<iI", data, 4)
    length, = struct.unpack_from("<I", data, 12)
    at = 16 + length
    at += _pad(at - 4, 4)
    k, = struct.unpack_from("<I", data, at)
    at += 4
    if k == 0:
        return sec + 1e-9 * nanosec, np.zeros((0, 2))
    at += _pad(at - 4, 8)
    return sec + 1e-9 * nanosec, np.frombuffer(data, "<f8", 7 * k, at).reshape(k, 7)[:, :2]


def twist_stamped_payload(sec: int, nanosec: int, frame_id: str, x: float, y: float) -> bytes:
    """A serialized TwistStamped of linear velocity (x, y, 0) and no rotation."""
    return _stamped_head(sec, nanosec, frame_id) + struct.pack("<6d", x, y, 0.0, 0.0, 0.0, 0.0)


def _first_two_after_header(data: bytes) -> tuple[float, float]:
    """The two float64 values right after the std_msgs/Header of a stamped message in CDR_LE."""
    length, = struct.unpack_from("<I", data, 12)
    at = 16 + length
    at += _pad(at - 4, 8)
    return struct.unpack_from("<2d", data, at)


def read_twist_linear_xy(data: bytes) -> tuple[float, float]:
    """(twist.linear.x, twist.linear.y) of a serialized TwistStamped."""
    if data[:4] != CDR_LE:
        msg = deserialize_message(data, TwistStamped)
        return msg.twist.linear.x, msg.twist.linear.y
    return _first_two_after_header(data)


def may_name_status(data: bytes, names=(), prefixes=()) -> bool:
    """Whether a serialized diagnostic_msgs/DiagnosticArray may hold a status named one of names, or whose name
    starts with one of prefixes, without converting it: a CDR string is its bytes then a NUL, so a message
    without those bytes holds no such status (a large array, such as the policy container's K statuses, is slow
    to convert). True may be a false alarm (the bytes in another field); False is certain."""
    return (any(name.encode() + b"\0" in data for name in names)
            or any(prefix.encode() in data for prefix in prefixes))


def read_pose_xy(data: bytes) -> tuple[float, float]:
    """(pose.position.x, pose.position.y) of a serialized PoseStamped."""
    return read_pose_stamped_xy(data)[1:]


def read_pose_stamped_xy(data: bytes) -> tuple[float, float, float]:
    """(header stamp in s, pose.position.x, pose.position.y) of a serialized PoseStamped."""
    if data[:4] != CDR_LE:
        msg = deserialize_message(data, PoseStamped)
        return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, msg.pose.position.x, msg.pose.position.y
    sec, nanosec = struct.unpack_from("<iI", data, 4)
    return (sec + 1e-9 * nanosec, *_first_two_after_header(data))
