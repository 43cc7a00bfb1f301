"""Walks every launch argument of every launch file (src/*/launch/*.launch.py) through the launch file's
own code: its LaunchDescription is built, each argument is given values its kind must accept and values it
must refuse, and the launch file's OpaqueFunction runs in a real launch context (what `ros2 launch` does
before it starts processes). Prints one JSON record per trial on stdout; test/test_launch_arguments.py runs
it in the ROS CLI's environment (launch_ros needs it) and judges the records.

    python test/launch_walk.py > records.json
"""
import glob
import importlib.util
import json
import os
import sys
import tempfile

from launch import LaunchContext
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.utilities import perform_substitutions
from launch_ros.actions import Node
from launch_ros.utilities import evaluate_parameters

from lgpf_robot_bridge.parameters import parameter_table
from lgpf_ros import launch_support as ls

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BRIDGE_PARAMETERS = parameter_table()
TEXT = {   # text arguments: values each must take
    'frame_id': ['map'], 'base_url': ['http://127.0.0.1:8080/v1'], 'model': ['qwen2.5-7b-instruct'],
    'base_address': ['10.0.0.1', 'base.local:11811'],
}
REQUIRED = {'robot.launch.py': {'robot_id': '0', 'base_address': '10.0.0.1'}}   # a value for each required argument the others run with


def samples(kind, default):
    """(values the kind must accept, values it must refuse), by the kind's own description."""
    if isinstance(kind, ls.Boolean):
        return ['true', 'false', 'True', 'FALSE'], ['0', '1', 'yes', 'no', 'on']
    if isinstance(kind, ls.Integer):
        low = 0 if kind.low is None else kind.low
        good = [low, low + 3 if kind.high is None else kind.high]
        bad = ['1.5', 'ten', '0x10'] + ([str(kind.low - 1)] if kind.low is not None else []) + \
              ([str(kind.high + 1)] if kind.high is not None else [])
        return [str(v) for v in good], bad
    if isinstance(kind, ls.Number):
        low = 0.0 if kind.low is None else kind.low
        good = [(low + kind.high) / 2, kind.high] if kind.high is not None else [low + 0.5, low + 3.5]
        if not kind.low_open:
            good.append(low)
        bad = ['nan', 'inf', 'x', '1,5'] + ([str(low - 1.0)] if kind.low is not None else []) + \
              ([str(low)] if kind.low_open else []) + ([str(kind.high + 1.0)] if kind.high is not None else [])
        return [repr(float(v)) for v in good], bad
    if isinstance(kind, ls.Choice):
        bad = ['bogus'] + [o.upper() for o in kind.options if o.upper() != o][:1]
        return list(kind.options), bad
    if isinstance(kind, ls.Either):
        good = [v for k in kind.kinds for v in samples(k, default)[0]]
        return good, ['0', '-1', 'yes', 'nan', 'off']   # refused by every part ('0': no 'off')
    if isinstance(kind, ls.Namespace):
        return ['swarm_a', '/team/swarm_b'], ['1swarm', 'a b', 'a-b', 'a//b']
    if isinstance(kind, ls.Directory):
        empty = tempfile.mkdtemp(prefix='lgpf_walk_')
        return [default], ['/nonexistent/lgpf', empty]
    if isinstance(kind, ls.Checked):   # checkpoints
        return ['imitation_claims', 'pic_k10'], ['no_such_actor', '/nonexistent/actor.npz']
    return None, []


def run(path, values):
    """The launch file's OpaqueFunction with these argument values: (nodes, [(executable, parameters)])."""
    spec = importlib.util.spec_from_file_location(os.path.basename(path).replace('.', '_'), path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    context = LaunchContext()
    declared = [e for e in description.entities if isinstance(e, DeclareLaunchArgument)]
    for arg in declared:
        context.launch_configurations[arg.name] = values.get(arg.name, perform_substitutions(context, arg.default_value))
    actions = []
    for entity in description.entities:
        if isinstance(entity, OpaqueFunction):
            actions += entity.execute(context) or []
    nodes = [a for a in actions if isinstance(a, Node)]
    params = []
    for node in nodes:
        merged = {}
        for item in evaluate_parameters(context, node._Node__parameters):
            if isinstance(item, dict):
                merged.update(item)
        params.append((node.node_executable, merged))
    return module, declared, params


def main():
    records = []
    for path in sorted(glob.glob(os.path.join(REPO, 'src', '*', 'launch', '*.launch.py'))):
        name = os.path.basename(path)
        module, declared, _ = run(path, REQUIRED.get(name, {}))
        table = getattr(module, 'ARGUMENTS', {})
        for arg in declared:
            typed = table.get(arg.name)
            record = {'file': name, 'arg': arg.name, 'description': arg.description,
                      'typed': isinstance(typed, ls.Arg)}
            if not record['typed']:
                records.append(record)
                continue
            record.update(accepts=typed.kind.accepts, arg_description=typed.description, empty=typed.empty)
            records.append(record)
            good, bad = samples(typed.kind, typed.default)
            if good is None:
                good = TEXT.get(arg.name)
                if good is None:
                    records.append({'file': name, 'arg': arg.name, 'problem': 'no sample values for this text argument'})
                    continue
            trials = [(v, True) for v in good] + [(v, False) for v in bad]
            trials.append(('', typed.empty is not None))   # empty: the files' value, or refused when required
            for value, expect in trials:
                trial = {'file': name, 'arg': arg.name, 'value': value, 'expect': expect}
                try:
                    _, _, params = run(path, {**REQUIRED.get(name, {}), arg.name: value})
                    trial.update(outcome='accepted', nodes=len(params))
                    parsed = typed.parse(value)
                    bridges = [p for exe, p in params if exe == 'bridge_node']
                    if arg.name in BRIDGE_PARAMETERS and bridges and parsed is not None:
                        trial['bridge_value'] = bridges[0].get(arg.name, '<not passed>')
                        trial['parsed'] = parsed
                        if arg.name == 'assist':
                            trial['bridge_patience'] = bridges[0].get('assist_patience')
                except Exception as error:   # what ros2 launch would print
                    trial.update(outcome='refused', error_type=type(error).__name__, message=str(error))
                records.append(trial)
    json.dump(records, sys.stdout)


if __name__ == '__main__':
    main()
