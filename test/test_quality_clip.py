"""The paper's CLIP score through the real loading and scoring path. No weights can be
downloaded here, so the test builds a tiny randomly initialised CLIP of the same architecture
family (ViT image tower, text transformer, byte-level BPE tokenizer), saves it the way a real
checkpoint is saved, and points the scorer at it."""
import numpy as np
import pytest

torch = pytest.importorskip("torch")
transformers = pytest.importorskip("transformers")

from lgpf_pattern_synth import SynthConfig, synthesize  # noqa: E402
from lgpf_pattern_synth.quality.clip_score import (NEGATIVE_POOL, ClipScorer,  # noqa: E402
                                                   ClipUnavailable, ClipWeightsMissing,
                                                   draw_negatives, shape_text)
from lgpf_pattern_synth.quality.render import box_image, fit_to_image  # noqa: E402


def _bytes_to_unicode():
    """GPT-2/CLIP byte -> printable character table."""
    bs = list(range(ord("!"), ord("~") + 1)) + list(range(ord("¡"), ord("¬") + 1)) + list(range(ord("®"), ord("ÿ") + 1))
    cs, n = bs[:], 0
    for b in range(256):
        if b not in bs:
            bs.append(b)
            cs.append(256 + n)
            n += 1
    return [chr(c) for c in cs]


def save_tiny_clip(path, logit_scale=None):
    from transformers import CLIPConfig, CLIPModel, CLIPTokenizer
    try:
        from transformers import CLIPImageProcessorPil as Processor
    except ImportError:
        from transformers import CLIPImageProcessor as Processor
    chars = _bytes_to_unicode()
    vocab = {c: i for i, c in enumerate(chars)}
    vocab.update({c + "</w>": len(chars) + i for i, c in enumerate(chars)})
    merges = [("o", "f</w>"), ("t", "h"), ("th", "e</w>"), ("b", "o"), ("bo", "x")]
    for a, b in merges:
        vocab[a + b] = len(vocab)
    vocab["<|startoftext|>"] = len(vocab)
    vocab["<|endoftext|>"] = len(vocab)
    tokenizer = CLIPTokenizer(vocab=vocab, merges=merges)
    config = CLIPConfig(
        text_config=dict(vocab_size=len(vocab), hidden_size=32, intermediate_size=64, num_hidden_layers=2,
                         num_attention_heads=2, max_position_embeddings=77,
                         bos_token_id=vocab["<|startoftext|>"], eos_token_id=vocab["<|endoftext|>"],
                         pad_token_id=vocab["<|endoftext|>"]),
        vision_config=dict(image_size=64, patch_size=16, hidden_size=32, intermediate_size=64,
                           num_hidden_layers=2, num_attention_heads=2),
        projection_dim=16)
    torch.manual_seed(0)
    model = CLIPModel(config)
    if logit_scale is not None:
        with torch.no_grad():
            model.logit_scale.fill_(logit_scale)
    model.save_pretrained(path)
    tokenizer.save_pretrained(path)
    Processor(size={"shortest_edge": 64}, crop_size={"height": 64, "width": 64}).save_pretrained(path)
    return str(path)


@pytest.fixture(scope="module")
def tiny_clip(tmp_path_factory):
    return ClipScorer(save_tiny_clip(tmp_path_factory.mktemp("tiny_clip")))


@pytest.fixture(scope="module")
def goals_r():
    return synthesize("the letter R", SynthConfig(robots=20))


def test_no_weights_configured_says_what_to_do(monkeypatch):
    monkeypatch.delenv("LGPF_CLIP_WEIGHTS", raising=False)
    with pytest.raises(ClipWeightsMissing, match="LGPF_CLIP_WEIGHTS.*clip-vit-large-patch14-336"):
        ClipScorer()
    with pytest.raises(ClipUnavailable, match="is not a directory"):
        ClipScorer("/nonexistent/clip")


def test_weights_come_from_the_environment(monkeypatch, tmp_path):
    path = save_tiny_clip(tmp_path / "env_clip")
    monkeypatch.setenv("LGPF_CLIP_WEIGHTS", path)
    assert ClipScorer().weights == path


def test_score_is_the_softmax_probability_of_the_true_text(tiny_clip, goals_r):
    negatives = ["a circle", "the letter E", "a star", "the letter K"]
    image = box_image(fit_to_image(goals_r, flip_y=True))
    texts = [shape_text("the letter R")] + [shape_text(n) for n in negatives]
    probs = tiny_clip.probabilities(image, texts)
    assert probs.shape == (5,) and probs.sum() == pytest.approx(1.0) and (probs > 0).all()
    assert tiny_clip.score(goals_r, "the letter R", negatives=negatives) == pytest.approx(probs[0])
    # The texts are scored independently of their order (padding and attention masks).
    np.testing.assert_allclose(tiny_clip.probabilities(image, texts[::-1]), probs[::-1], rtol=1e-5)


def test_the_image_matters(tiny_clip, goals_r):
    negatives = ["a circle", "the letter E", "a star", "the letter K"]
    other = np.random.default_rng(3).uniform(-2.6, 2.6, (20, 2))
    assert tiny_clip.score(goals_r, "the letter R", negatives=negatives) != pytest.approx(
        tiny_clip.score(other, "the letter R", negatives=negatives), abs=1e-6)


def test_a_model_without_preference_gives_one_fifth(tmp_path, goals_r):
    flat = ClipScorer(save_tiny_clip(tmp_path / "flat", logit_scale=-30.0))   # exp(-30): all logits ~0
    assert flat.score(goals_r, "the letter R", rng=np.random.default_rng(1)) == pytest.approx(0.2, abs=1e-6)


def test_negatives_are_four_distinct_other_shapes():
    rng = np.random.default_rng(0)
    for _ in range(50):
        neg = draw_negatives("the letter R", rng)
        assert len(neg) == 4 == len(set(neg)) and "the letter R" not in neg
        assert set(neg) <= set(NEGATIVE_POOL)
    assert draw_negatives("an ellipse", np.random.default_rng(5)) == draw_negatives("an ellipse", np.random.default_rng(5))


def test_the_harness_prints_a_clip_row_with_weights_and_says_when_there_are_none(tmp_path, capsys, monkeypatch):
    from lgpf_pattern_synth.synth_eval import main
    monkeypatch.delenv("LGPF_CLIP_WEIGHTS", raising=False)
    weights = save_tiny_clip(tmp_path / "cli_clip")
    assert main(["--shapes", "R", "ellipse", "--backends", "builtin", "--clip-weights", weights,
                 "--png", str(tmp_path / "grid.png")]) == 0
    out = capsys.readouterr().out
    clip_rows = [line for line in out.splitlines() if line.startswith(" " * 22 + "CLIP ")]
    assert len(clip_rows) == 1 and clip_rows[0].count("+-") == 2
    assert (tmp_path / "grid.png").stat().st_size > 0
    assert main(["--shapes", "R", "--backends", "builtin", "--png", ""]) == 0
    out = capsys.readouterr().out
    assert "CLIP score skipped: no CLIP weights configured" in out
    assert not [line for line in out.splitlines() if line.startswith(" " * 22 + "CLIP ")]
