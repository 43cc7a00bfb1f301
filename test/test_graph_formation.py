"""Formation quality of the full graph with the shipped trained checkpoint, through lgpf-up over real
DDS: K = 10 forms a letter to completion >= 0.9; a chained prompt reaches its last shape; the
diff-drive robots behind the bridge form a shape. Skipped until a trained checkpoint is shipped.
The holonomic runs use --lockstep at 4x so that machine load slows the sim rather than delaying commands."""
import pytest
from test_graph_support import lgpf_up, shipped_checkpoint

CHECKPOINT = shipped_checkpoint()
pytestmark = pytest.mark.skipif(CHECKPOINT is None, reason="no trained PIC checkpoint shipped "
                                "in lgpf_policy/data/checkpoints yet")


def test_full_graph_k10_forms_a_letter(ros_domain, tmp_path):
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "the letter R", "--formed-at", "0.9",
                            "--rate-factor", "4", "--lockstep", "--timeout", "45")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert metrics["completion"] >= 0.9, metrics


def test_chained_prompt_reaches_its_last_shape(ros_domain, tmp_path):
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "a circle, then the letter E",
                            "--formed-at", "0.9", "--rate-factor", "4", "--lockstep", "--timeout", "60")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert [s["shape"] for s in metrics["shapes"]] == ["a circle", "the letter E"]
    assert metrics["shapes"][-1]["completion"] >= 0.9


def test_diff_drive_robots_behind_the_bridge_form_a_shape(ros_domain, tmp_path):
    proc, metrics = lgpf_up(tmp_path, "--robots", "10", "--prompt", "a circle", "--dynamics", "diff_drive",
                            "--formed-at", "0.8", "--rate-factor", "2", "--timeout", "90")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert metrics["completion"] >= 0.8, metrics
