"""ROS parameters declared from one table per node: descriptors, validation at start and at
`ros2 param set`, and a hook that applies a change or refuses it with a reason.

Every parameter is declared with a ParameterDescriptor (description, range, read_only) and dynamic
typing, so "-p rate_factor:=2" (an integer for a float) is accepted and converted here, while a
value of the wrong kind ("robots banana") is refused with a message that names the parameter.
A parameter whose change cannot take effect while the node runs is read_only: `ros2 param set`
then answers "Trying to set a read-only parameter" instead of reporting a success that changes
nothing.
"""
from __future__ import annotations

import ast
import inspect
import math
import textwrap
from dataclasses import dataclass
from typing import Any, Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.parameter import Parameter


@dataclass(frozen=True)
class Param:
    """One parameter: its default (which also fixes its kind: bool, int, float, str, list of float
    or None for an optional list of float), what it means, and what it may be."""

    default: Any
    description: str = ""
    low: float | None = None
    """Smallest allowed value (inclusive, or exclusive with low_open)."""
    high: float | None = None
    """Largest allowed value (inclusive)."""
    low_open: bool = False
    choices: tuple = ()
    dynamic: bool = False
    """True: a change at run time takes effect (the node's apply hook handles it); False: read_only."""

    @property
    def kind(self) -> type:
        if self.default is None:
            return list
        return type(self.default)

    def constraint_text(self) -> str:
        parts = []
        if self.choices:
            parts.append("one of " + ", ".join(str(c) if c != "" else "''" for c in self.choices))
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high is not None:
            parts.append(f"<= {self.high:g}")
        return "; ".join(parts)

    def descriptor(self, name: str) -> ParameterDescriptor:
        d = ParameterDescriptor(name=name, description=self.description, read_only=not self.dynamic,
                                dynamic_typing=True, additional_constraints=self.constraint_text())
        if self.kind is float and (self.low is not None or self.high is not None):
            d.floating_point_range = [FloatingPointRange(
                from_value=-math.inf if self.low is None else float(self.low),
                to_value=math.inf if self.high is None else float(self.high))]
        elif self.kind is int and self.low is not None and self.high is not None:
            d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)]
        return d

    def check(self, name: str, value):
        """The value converted to this parameter's kind; ValueError naming the parameter otherwise."""
        kind = self.kind
        if kind is bool:
            if not isinstance(value, bool):
                raise ValueError(f"{name} must be true or false, got {value!r}")
            return value
        if kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{name} must be an integer, got {value!r}")
        elif kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name} must be a number, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        elif kind is str:
            if not isinstance(value, str):
                raise ValueError(f"{name} must be a string, got {value!r}")
        elif kind is list:
            if value is None:
                return []
            if isinstance(value, (str, bytes, bool, int, float)) or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value):
                raise ValueError(f"{name} must be a list of finite numbers, got {value!r}")
            return [float(v) for v in value]
        if self.choices and value not in self.choices:
            raise ValueError(f"{name} must be one of {', '.join(map(str, self.choices))}, got {value!r}")
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            raise ValueError(f"{name} must be {'>' if self.low_open else '>='} {self.low:g}, got {value!r}")
        if self.high is not None and value > self.high:
            raise ValueError(f"{name} must be <= {self.high:g}, got {value!r}")
        return value


class _Docs(dict):
    def __missing__(self, name):   # no docstring (or no source to read it from): the name in words
        return name.replace("_", " ")


def field_docs(cls) -> dict[str, str]:
    """The attribute docstrings of a dataclass (the string under each field), by field name; a field
    without one reads as its name in words."""
    docs = _Docs()
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError, SyntaxError):
        return docs
    body = tree.body[0].body
    for stmt, nxt in zip(body, body[1:]):
        if (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name) and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str)):
            docs[stmt.target.id] = " ".join(nxt.value.value.split())
    return docs


def declare_parameters(node, table: dict[str, Param],
                       apply: Callable[[dict], None] | None = None) -> dict[str, Any]:
    """Declares every parameter of table on node and returns their checked values (ValueError names
    the first bad one). apply(changes) is called on a `ros2 param set` of dynamic parameters, with
    the checked new values; it makes them take effect or raises ValueError to refuse the change."""
    values = {}
    for name, spec in table.items():
        full = spec.descriptor(name)
        if spec.default is None:   # an optional list: unset, or numbers of either type
            raw = node.declare_parameter(name, None, full).value
            values[name] = spec.check(name, raw)
            continue
        # declared writable and without ranges first, so a bad value gets this module's message
        # (naming the parameter) and an integer can be stored as the float it means
        raw = node.declare_parameter(name, spec.default, ParameterDescriptor(
            name=name, description=spec.description, dynamic_typing=True)).value
        values[name] = value = spec.check(name, raw)
        if type(value) is not type(raw):
            node.set_parameters([Parameter(name, value=value)])
        node.set_descriptor(name, full)

    def on_set(params) -> SetParametersResult:
        changes = {}
        try:
            for p in params:
                spec = table.get(p.name)
                if spec is None:
                    continue   # not ours (use_sim_time ...): rclpy's own rules apply
                if not spec.dynamic:
                    raise ValueError(f"{p.name} cannot change while the node runs; restart it with "
                                     f"-p {p.name}:=<value>")
                changes[p.name] = spec.check(p.name, p.value)
            if changes:
                if apply is None:
                    raise ValueError(f"{', '.join(changes)} cannot change while the node runs")
                apply(changes)
        except ValueError as error:
            node.get_logger().warn(f"parameter change refused: {error}")
            return SetParametersResult(successful=False, reason=str(error))
        if changes:
            node.get_logger().info("parameters changed: " + ", ".join(f"{k}={v!r}" for k, v in changes.items()))
        return SetParametersResult(successful=True)

    def as_declared_kind(params):
        # an integer for a float parameter is stored as the float it means
        return [Parameter(p.name, value=float(p.value))
                if p.name in table and table[p.name].kind is float and type(p.value) is int else p
                for p in params]

    node.add_pre_set_parameters_callback(as_declared_kind)
    node.add_on_set_parameters_callback(on_set)
    return values
