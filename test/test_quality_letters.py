"""Offline letter score (RapidOCR's recognition network shipped in rapidocr-onnxruntime)."""
import itertools
import string

import numpy as np
import pytest

pytest.importorskip("rapidocr_onnxruntime")

from lgpf_pattern_synth import SynthConfig, synthesize  # noqa: E402
from lgpf_pattern_synth.quality.letters import (DIGITS, LetterRecognizer,  # noqa: E402
                                                _ctc_single_symbol_logprob)


@pytest.fixture(scope="module")
def recognizer():
    return LetterRecognizer()


@pytest.mark.parametrize("letter", ["E", "K", "R", "Z", "A", "S"])
def test_a_builtin_letter_reads_as_itself(recognizer, letter):
    goals = synthesize(f"the letter {letter}", SynthConfig(robots=20))
    best, p = recognizer.read(goals)
    assert best == letter
    assert recognizer.score(goals, letter) == p > 0.9


# The K each glyph of builtin_shapes._ROBOT_GLYPHS was redrawn for: few robots (10-12) or drawn bold (30-35).
REDRAWN_FOR = {"M": 12, "C": 12, "G": 12, "K": 12, "L": 12, "6": 12, "9": 12, "F": 30,
               "H": 10, "N": 10, "O": 10, "Q": 11, "3": 10, "8": 10, "D": 10, "B": 11, "U": 35}


def test_the_redrawn_glyphs_read_better_than_the_fonts_where_they_were_redrawn_for(recognizer):
    """At the K each redrawn glyph was made for (REDRAWN_FOR), where the font's glyph reads worse,
    the redrawn one reads better."""
    from lgpf_pattern_synth import builtin_shapes
    from lgpf_pattern_synth.synthesis import _goals_from_strokes
    assert set(builtin_shapes._ROBOT_GLYPHS) == set(REDRAWN_FOR)
    for symbol in builtin_shapes._ROBOT_GLYPHS:
        font = builtin_shapes.font_strokes(symbol)
        k = REDRAWN_FOR[symbol]
        cfg = SynthConfig(robots=k)
        before = recognizer.score(_goals_from_strokes(symbol, font, cfg)[0], symbol)
        now = recognizer.score(synthesize(f"the {'digit' if symbol.isdigit() else 'letter'} {symbol}", cfg), symbol)
        assert now > before and now > 0.9, (symbol, k, before, now)


def test_a_u_with_its_goals_crowded_onto_its_bowl_reads_better_than_spread_evenly(recognizer, monkeypatch):
    from lgpf_pattern_synth import geometry
    for k in (10, 12, 14):
        cfg = SynthConfig(robots=k)
        now = recognizer.score(synthesize("the letter U", cfg), "U")
        with monkeypatch.context() as m:
            m.setattr(geometry, "HAIRPIN_WEIGHT", 0.0)
            even = recognizer.score(synthesize("the letter U", cfg), "U")
        assert now > even and now > 0.9, (k, even, now)


def test_random_scatter_scores_low(recognizer):
    rng = np.random.default_rng(7)
    scores = [recognizer.score(rng.uniform(-2.6, 2.6, (20, 2)), letter) for letter in "EKRZABMS"]
    assert np.median(scores) < 0.2


def test_probabilities_cover_the_26_letters(recognizer):
    probs = recognizer.letter_probabilities(synthesize("the letter R", SynthConfig(robots=15)))
    assert sorted(probs) == list(string.ascii_uppercase)
    assert sum(probs.values()) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="A-Z or 0-9"):
        recognizer.score(np.zeros((3, 2)) + [[0, 0], [1, 0], [0, 1]], "%")


@pytest.mark.parametrize("digit", list(string.digits))
def test_a_builtin_digit_reads_as_itself_among_the_digits(recognizer, digit):
    goals = synthesize(f"the digit {digit}", SynthConfig(robots=20))
    best, p = recognizer.read(goals, alphabet=DIGITS)
    assert best == digit and recognizer.score(goals, digit) == p > 0.9


def test_digits_are_scored_among_the_digits_only(recognizer):
    goals = synthesize("the digit 8", SynthConfig(robots=20))
    probs = recognizer.letter_probabilities(goals, alphabet=DIGITS)
    assert sorted(probs) == list(string.digits) and sum(probs.values()) == pytest.approx(1.0)
    # The same pattern as a letter is scored among A-Z: an O is not marked down for looking like 0.
    ring = synthesize("the letter O", SynthConfig(robots=20))
    assert recognizer.score(ring, "O") > 0.9 and recognizer.score(ring, "0") > 0.5
    rng = np.random.default_rng(3)
    assert np.median([recognizer.score(rng.uniform(-2.6, 2.6, (20, 2)), d) for d in "0123456789"]) < 0.3


def test_image_points_and_world_goals_agree(recognizer):
    goals = synthesize("the letter K", SynthConfig(robots=20))
    image = np.column_stack((goals[:, 0], -goals[:, 1]))   # y down, any scale
    assert recognizer.score(image * 37.0, "K", image_points=True) == pytest.approx(recognizer.score(goals, "K"))


def test_the_crop_is_square_with_the_glyph_centred_on_white(recognizer):
    goals = synthesize("the letter I", SynthConfig(robots=10))   # a tall, thin glyph
    img = np.asarray(recognizer.stroke_image(goals))
    assert img.shape[0] == img.shape[1]
    ink = np.argwhere(img < 128)
    (y0, x0), (y1, x1) = ink.min(axis=0), ink.max(axis=0)
    margin = 0.1 * img.shape[0]
    assert min(y0, x0) > margin and max(y1, x1) < img.shape[0] - margin
    assert abs((x0 + x1) / 2 - img.shape[1] / 2) < 3 and abs((y0 + y1) / 2 - img.shape[0] / 2) < 3
    # The boxes are grown and blurred: far more dark pixels than 10 boxes of 20x20 at this scale.
    assert (img < 128).sum() > 3 * 10 * 20 ** 2


def test_boxes_at_the_edge_of_a_sparse_pattern_are_drawn_whole(recognizer):
    # Three goals in a row: fitted 444 px wide, boxes of 0.8 x the 222 px gap (178 px), far wider
    # than the 34 px the fitted picture leaves at its edge; every box is drawn whole.
    img = np.asarray(recognizer.stroke_image(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])))
    ink = np.argwhere(img < 128)
    width = ink[:, 1].max() - ink[:, 1].min() + 1
    height = ink[:, 0].max() - ink[:, 0].min() + 1
    assert abs(width - (444 + 0.8 * 222)) < 6 and abs(height - 0.8 * 222) < 6


def test_ctc_single_symbol_probability_matches_brute_force():
    rng = np.random.default_rng(0)
    q = rng.dirichlet(np.ones(4), size=5)                  # T = 5, blank + 3 symbols
    brute = np.zeros(3)
    for path in itertools.product(range(4), repeat=5):
        # CTC collapse: merge repeats, then drop blanks.
        collapsed = [c for i, c in enumerate(path) if i == 0 or c != path[i - 1]]
        label = [c for c in collapsed if c != 0]
        if len(label) == 1:
            brute[label[0] - 1] += np.prod(q[np.arange(5), path])
    got = np.exp(_ctc_single_symbol_logprob(np.log(q)))
    np.testing.assert_allclose(got, brute, rtol=1e-10)
