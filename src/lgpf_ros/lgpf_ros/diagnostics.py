"""A node's word on /diagnostics: one DiagnosticStatus with its values as key-value pairs, in a stamped
DiagnosticArray. Every node of the graph reports this way."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def status(name: str, level, message: str, values: dict | None = None, hardware_id: str = "lgpf") -> DiagnosticStatus:
    """One status; values' keys and values are written as strings."""
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=str(k), value=str(v)) for k, v in (values or {}).items()])


def diagnostic_array(node, statuses, stamp=None) -> DiagnosticArray:
    """The statuses in one array, stamped with `stamp` (a builtin_interfaces Time) or the node's clock."""
    array = DiagnosticArray(status=list(statuses))
    array.header.stamp = stamp if stamp is not None else node.get_clock().now().to_msg()
    return array
