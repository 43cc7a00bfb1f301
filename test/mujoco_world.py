"""A MuJoCo world of K TurtleBot-class differential-drive bases (ROS-free; pip `mujoco`).

Each base: a 0.15 m-radius, ~1 kg chassis on a free joint, two wheels (radius 0.033 m, 0.16 m apart) on
hinge joints driven by velocity actuators whose torque is limited (about 2 m/s^2 for the whole base),
and two frictionless casters; the floor has friction, and chassis collide with each other. The world
takes (v, omega) per robot as a real base driver would: wheel rim speeds v -/+ omega b / 2, each clipped
to the wheel-speed limit (a clipped command is counted), and reports each robot's pose (x, y, yaw), the
robot pairs in contact and the closest distance between two centres.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class BaseSpec:
    """One base's build and limits (SI units)."""

    radius: float = 0.15
    mass: float = 1.0
    wheel_radius: float = 0.033
    wheel_base: float = 0.16
    max_wheel_speed: float = 0.22
    """m/s: the base's own limit; faster commands are clipped (and counted)."""
    max_accel: float = 2.0
    """m/s^2 the wheel torques can give the whole base (forcerange of each wheel's actuator)."""
    timestep: float = 0.002


def _mjcf(starts: np.ndarray, yaws: np.ndarray, spec: BaseSpec, half_width: float) -> str:
    r, w = spec.radius, spec.wheel_radius
    torque = 0.5 * spec.mass * spec.max_accel * w          # per wheel: half the base's force at the rim
    bodies, actuators = [], []
    for i, ((x, y), yaw) in enumerate(zip(starts, yaws)):
        bodies.append(f'''
    <body name="robot_{i}" pos="{x:.4f} {y:.4f} 0" euler="0 0 {math.degrees(yaw):.3f}">
      <freejoint name="free_{i}"/>
      <geom name="chassis_{i}" type="cylinder" size="{r} 0.03" pos="0 0 0.07" mass="{0.8 * spec.mass}"
            contype="4" conaffinity="4" rgba="0.8 0.3 0.3 1"/>
      <geom name="caster_f_{i}" type="sphere" size="0.012" pos="{0.7 * r} 0 0.012" mass="0.01" condim="1" priority="1"
            contype="2" conaffinity="1"/>
      <geom name="caster_b_{i}" type="sphere" size="0.012" pos="{-0.7 * r} 0 0.012" mass="0.01" condim="1" priority="1"
            contype="2" conaffinity="1"/>
      <body name="wheel_l_{i}" pos="0 {spec.wheel_base / 2} {w}">
        <joint name="left_{i}" type="hinge" axis="0 1 0" damping="0.0005"/>
        <geom type="cylinder" size="{w} 0.008" euler="90 0 0" mass="{0.09 * spec.mass}" friction="1.2 0.005 0.0001"
              contype="2" conaffinity="1"/>
      </body>
      <body name="wheel_r_{i}" pos="0 {-spec.wheel_base / 2} {w}">
        <joint name="right_{i}" type="hinge" axis="0 1 0" damping="0.0005"/>
        <geom type="cylinder" size="{w} 0.008" euler="90 0 0" mass="{0.09 * spec.mass}" friction="1.2 0.005 0.0001"
              contype="2" conaffinity="1"/>
      </body>
    </body>''')
        for side in ("left", "right"):
            actuators.append(f'<velocity joint="{side}_{i}" kv="0.2" forcelimited="true" '
                             f'forcerange="{-torque:.5f} {torque:.5f}"/>')
    return f'''<mujoco model="lgpf_bases">
  <option timestep="{spec.timestep}" integrator="implicitfast" cone="elliptic"/>
  <worldbody>
    <geom name="floor" type="plane" size="{half_width + 1} {half_width + 1} 0.1" friction="1.0 0.005 0.0001"
          contype="1" conaffinity="1"/>{''.join(bodies)}
  </worldbody>
  <actuator>
    {chr(10).join(actuators)}
  </actuator>
</mujoco>'''


class MujocoBases:
    """K bases in one MuJoCo model: set_command(i, v, omega), step(seconds), poses(), contacts()."""

    def __init__(self, starts, yaws, spec: BaseSpec = BaseSpec(), half_width: float = 3.0):
        self.spec = spec
        self.k = len(starts)
        self.model = mujoco.MjModel.from_xml_string(_mjcf(np.asarray(starts), np.asarray(yaws), spec, half_width))
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self.chassis = np.array([mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, f"chassis_{i}")
                                 for i in range(self.k)])
        self.owner = {int(g): i for i, g in enumerate(self.chassis)}
        self.qpos = np.array([self.model.jnt_qposadr[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT,
                                                                       f"free_{i}")] for i in range(self.k)])
        self.commands = 0
        self.clipped = 0
        self.last_command = [(None, np.zeros(2)) for _ in range(self.k)]
        self.contact_steps = 0          # physics steps with at least one pair of chassis touching
        self.pairs_seen: set[tuple[int, int]] = set()
        self.touch_starts: list[tuple[float, int, int]] = []   # (sim s, a, b) each time a pair starts touching
        self._touching: set[tuple[int, int]] = set()
        self.closest = math.inf

    def set_command(self, i: int, v: float, omega: float, t: float) -> bool:
        """The base driver at time t: (v m/s, omega rad/s) -> wheel rim speeds, each clipped to
        max_wheel_speed. True when the base had to clip it: a wheel speed beyond the limit, or a change
        from the last command faster than max_accel allows (the torque-limited wheels lag it)."""
        s = self.spec
        rims = np.array([v - 0.5 * s.wheel_base * omega, v + 0.5 * s.wheel_base * omega])
        too_fast = bool(np.any(np.abs(rims) > s.max_wheel_speed + 1e-6))
        rims = np.clip(rims, -s.max_wheel_speed, s.max_wheel_speed)
        last_t, last = self.last_command[i]
        step = max(t - last_t, 0.01) if last_t is not None else 0.02
        too_sudden = bool(np.any(np.abs(rims - last) > s.max_accel * step + 1e-6))
        self.data.ctrl[2 * i:2 * i + 2] = rims / s.wheel_radius
        self.last_command[i] = (t, rims)
        self.commands += 1
        self.clipped += too_fast or too_sudden
        return too_fast or too_sudden

    def step(self, seconds: float) -> None:
        for _ in range(max(1, int(round(seconds / self.spec.timestep)))):
            mujoco.mj_step(self.model, self.data)
            touching = self.contacts()
            if touching:
                self.contact_steps += 1
                self.pairs_seen |= touching
            self.touch_starts += [(self.time(), a, b) for a, b in sorted(touching - self._touching)]
            self._touching = touching
        p = self.poses()[:, :2]
        d = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1))
        d[np.diag_indices(self.k)] = np.inf
        self.closest = min(self.closest, float(d.min()))

    def contacts(self) -> set[tuple[int, int]]:
        """Robot pairs whose chassis touch now."""
        out = set()
        for c in self.data.contact[:self.data.ncon]:
            a, b = self.owner.get(int(c.geom1)), self.owner.get(int(c.geom2))
            if a is not None and b is not None:
                out.add((min(a, b), max(a, b)))
        return out

    def poses(self) -> np.ndarray:
        """[K, 3] (x, y, yaw) of each chassis."""
        q = self.data.qpos
        out = np.zeros((self.k, 3))
        for i, a in enumerate(self.qpos):
            w, x, y, z = q[a + 3:a + 7]
            out[i] = q[a], q[a + 1], math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return out

    def time(self) -> float:
        return float(self.data.time)
