"""lgpf-replay: a run recorded with `lgpf-up --bag DIR` drawn again and scored again from the bag alone.

Reads the bag's messages in log-time order (lgpf_bringup.bag, mcap-ros2-support), feeds them to the same
TrajectoryRecorder and the same goal-set rule as lgpf-up's monitor (a goal set counts once the synth
node's status names its stamp, and carries the label that status gives it: the part of the prompt that
made it, whoever sent that prompt), and scores each shape with lgpf_sim.world.metrics: the four metrics equal
those lgpf-up wrote with --metrics-json. --record draws the run as lgpf-up --record does (GIF + PNG).
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from lgpf_bringup.bag import BagError, read_messages, read_metadata
from lgpf_sim.world.recording import (TrajectoryRecorder, named_shape, print_shape_metrics, shape_label,
                                     write_recording)

POSE_TOPIC = re.compile(r"^/robot_(\d+)/pose$")
METRICS = ("completion", "collisions", "inter_agent_distance", "time_to_formation")


def _stamp(header) -> str:
    return f"{header.stamp.sec}.{header.stamp.nanosec:09d}"


def replay(path: Path) -> tuple[TrajectoryRecorder, dict]:
    """The recorder rebuilt from the bag, and the run's facts (robots, dt, radius, half_width, prompt)."""
    from lgpf_pattern_synth.synthesis import split_chain

    meta = read_metadata(path)
    messages = list(read_messages(path))
    robots = int(meta["robots"]) if "robots" in meta else 1 + max(
        (int(POSE_TOPIC.match(m.topic).group(1)) for m in messages if POSE_TOPIC.match(m.topic)), default=-1)
    if robots < 1:
        raise BagError(f"{path}: no /robot_<i>/pose messages and no lgpf.robots in metadata.yaml")
    facts = {"robots": robots, "dt": float(meta.get("dt", 0.1)), "radius": float(meta.get("radius", 0.15)),
             "half_width": float(meta.get("half_width", 3.0)), "prompt": None}
    recorder = TrajectoryRecorder(robots, facts["dt"])
    labels: list[str] = []   # the first prompt's chain: the labels where the synth node gave none
    pending: dict[str, tuple] = {}
    named: dict[str, tuple] = {}

    def accept(stamp):   # GraphMonitor._accept's rule
        if stamp in pending and stamp in named:
            goals, wall = pending.pop(stamp)
            label, shape, shapes = shape_label(named[stamp], labels, len(recorder.segments) + 1)
            recorder.on_goals(goals, label, wall, shape, shapes)

    for m in messages:
        msg, topic = m.message, m.topic
        pose = POSE_TOPIC.match(topic)
        if pose:
            i = int(pose.group(1))
            if i < robots:
                stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                recorder.on_pose(i, stamp, msg.pose.position.x, msg.pose.position.y)
        elif topic == "/lgpf/prompt" and facts["prompt"] is None:
            facts["prompt"] = msg.data
            labels = split_chain(msg.data)
        elif topic == "/lgpf/goals":
            stamp = _stamp(msg.header)
            pending[stamp] = ([(p.position.x, p.position.y) for p in msg.poses], m.log_time_ns * 1e-9)
            accept(stamp)
        elif topic == "/diagnostics":
            for s in msg.status:
                if s.name.startswith("lgpf_pattern_synth"):
                    values = {kv.key: kv.value for kv in s.values}
                    stamp = values.get("goals_stamp", "")
                    if stamp and stamp not in named:
                        named[stamp] = named_shape(values)
                        accept(stamp)
    return recorder, facts


def scores(recorder: TrajectoryRecorder, facts: dict) -> dict:
    """lgpf-up's --metrics-json layout, restricted to what the bag holds: the four metrics of the last
    shape and, per shape, its goals, steps and metrics."""
    shapes = []
    for k in range(len(recorder.segments)):
        m = recorder.metrics(k, facts["radius"])
        shapes.append({key: m[key] for key in ("shape", "goals", "steps", *METRICS) if key in m})
    last = shapes[-1] if shapes else {}
    return {"prompt": facts["prompt"], "robots": facts["robots"], **{k: last.get(k) for k in METRICS},
            "shapes": shapes}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="lgpf-replay", description=__doc__.split("\n\n")[0])
    p.add_argument("bag", type=Path, help="the bag directory lgpf-up --bag wrote (or its .mcap file)")
    p.add_argument("--record", type=Path, default=None, help="draw the run: out.gif (+ out.png) or out.png")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--metrics-json", type=Path, default=None, help="write the metrics here")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        recorder, facts = replay(args.bag)
    except BagError as e:
        print(f"lgpf-replay: {e}", file=sys.stderr)
        return 2
    result = scores(recorder, facts)
    if not result["shapes"]:
        print(f"lgpf-replay: {args.bag}: no goal set of the synth node in the bag", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        print(f"lgpf-replay: {args.bag}: {facts['robots']} robots, prompt {facts['prompt']!r}")
        print_shape_metrics(result["shapes"])
    if args.metrics_json:
        args.metrics_json.parent.mkdir(parents=True, exist_ok=True)
        args.metrics_json.write_text(json.dumps(result, indent=1) + "\n")
    if args.record:
        for path in write_recording(recorder, args.record, facts["half_width"], facts["radius"]):
            print(f"lgpf-replay: recording written to {path}", file=sys.stderr if args.json else sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
