"""What the synth node refuses, over real DDS: a prompt longer than max_prompt_chars (the parameter the
refusal names, set with -p), and a chain with a step left empty ('the letter R, then'); each an ERROR on
/diagnostics naming the cause, the node still running and answering the next prompt; lgpf-up refuses
such a --prompt before it starts a node."""
import os
import signal

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseArray
from std_msgs.msg import String

from conftest import PYTHON, wait_for
from helpers import LATCHED, RELIABLE, Probe, params
from shutdown_check import environment, start


def test_the_length_limit_is_the_parameter_it_names_and_an_empty_chain_step_is_refused(ros_domain, tmp_path):
    run_dir = tmp_path / "synth"
    proc = start([PYTHON, "-m", "lgpf_pattern_synth.synth_node", *params(), "-p", "robots:=4",
                  "-p", "max_prompt_chars:=20"], run_dir, environment(ros_domain, run_dir))
    probe = Probe()
    try:
        probe.subscribe("/diagnostics", DiagnosticArray, RELIABLE, keep=5000)
        goals = probe.subscribe("/lgpf/goals", PoseArray, LATCHED)
        prompt = probe.publisher("/lgpf/prompt", String, RELIABLE)
        wait_for(lambda: prompt.get_subscription_count() > 0, 60, message="the synth node subscribing to prompts")

        def error(words):
            return wait_for(lambda: [s for s in probe.diagnostics("synth_node")
                                     if s.level == DiagnosticStatus.ERROR and words in s.message]
                            or proc.poll() is not None, 30, message=f"an ERROR saying {words!r}")

        prompt.publish(String(data="a circle, then a square"))          # 23 characters
        refused = error("characters long")
        assert proc.poll() is None, (run_dir / "out.log").read_text()
        assert "at most 20 are accepted (max_prompt_chars)" in refused[0].message, refused[0].message
        prompt.publish(String(data="the letter R, then"))
        refused = error("names no shape")
        assert "after its last 'then'" in refused[0].message, refused[0].message
        assert not goals, "a refused prompt published goals"
        prompt.publish(String(data="the letter R"))
        wait_for(lambda: goals and len(goals[-1].poses) == 4, 60, message="4 goals for the letter R")
    finally:
        probe.close()
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=20)


def test_lgpf_up_refuses_such_a_prompt_before_starting_any_node(tmp_path):
    import subprocess
    for prompt, words in [("the letter R, then", "names no shape after its last 'then'"), ("", "the prompt is empty")]:
        out = subprocess.run([PYTHON, "-m", "lgpf_bringup.up", "--robots", "3", "--prompt", prompt,
                              "--log-dir", str(tmp_path / "logs")], capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr
        assert "lgpf-up: --prompt: " in out.stderr and words in out.stderr, out.stderr
