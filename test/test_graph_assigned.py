"""The sensed/5 actor (imitation_assigned) through the real graph: lgpf-up --checkpoint imitation_assigned puts
its observation (sensed_assigned) on every node that observes, and the sim node and the policy container over
real DDS (lockstep) form K = 10's letter with it to completion 1.0."""
from helpers import lgpf_up


def test_lgpf_up_with_the_sensed5_checkpoint_forms_k10(ros_domain, tmp_path):
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "the letter K", "--checkpoint",
                            "imitation_assigned", "--formed-at", "1.0", "--rate-factor", "4", "--lockstep",
                            "--timeout", "150", timeout=240)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert metrics["completion"] == 1.0, metrics
    assert "imitation_assigned" in proc.stdout.splitlines()[0] + str(metrics.get("checkpoint", "")), proc.stdout
    params = "".join(p.read_text() for p in (tmp_path / "logs").glob("*.params.yaml"))
    assert "sensed_assigned" in params     # the sim node computed sensed/5
