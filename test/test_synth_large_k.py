"""Synthesis at K = 1000 in the arena grown to the density of K = 30 (lgpf-eval --density-robots 30):
where the outline cannot hold K even drawn max_lanes thick, a closed outline is filled
(silhouette.fill_silhouette) and text is drawn in as many lanes as stay legible
(silhouette.legible_lanes); the letter judge and the fill judge (quality.beyond_outline) accept
them, and what cannot stay legible is refused saying why."""
import numpy as np
import pytest

from lgpf_pattern_synth import ShapeDoesNotFit, SynthConfig, synthesize
from lgpf_pattern_synth.geometry import min_pairwise_distance, resample_to_k
from lgpf_pattern_synth.quality.beyond_outline import fill_fidelity, word_letter_scores
from lgpf_pattern_synth.silhouette import fill_silhouette, hex_lattice, silhouette
from lgpf_pattern_synth.synth_eval import reference_strokes
from lgpf_sim.world.config import WorldConfig

K = 1000


@pytest.fixture(scope="module")
def cfg():
    return SynthConfig(robots=K, half_width=WorldConfig().for_robots(K, 30).half_width)


@pytest.fixture(scope="module")
def recognizer():
    pytest.importorskip("rapidocr_onnxruntime")
    from lgpf_pattern_synth.quality.letters import LetterRecognizer
    return LetterRecognizer()


def _check(goals, cfg):
    assert goals.shape == (cfg.robots, 2) and np.isfinite(goals).all()
    assert min_pairwise_distance(goals) >= cfg.min_spacing * (1 - 1e-9)          # >= 3R
    assert np.abs(goals).max() <= cfg.arena_limit + 1e-9                         # inside the arena


@pytest.mark.parametrize("prompt", ["a heart", "a star", "a heart next to a star"])
def test_a_closed_outline_is_filled_with_exactly_k_goals_the_fill_judge_accepts(prompt, cfg):
    goals = synthesize(prompt, cfg)
    _check(goals, cfg)
    score = fill_fidelity(goals, reference_strokes(prompt))
    assert score.outline.coverage > 0.9 and score.outline.chamfer < 0.01       # the outline drawn whole
    assert score.area_coverage > 0.95 and score.outside == 0.0                  # and the inside filled evenly
    assert score.outline_goals < K / 3                                          # a fill, not a thick outline


def test_the_letter_t_is_drawn_in_more_lanes_and_reads_as_a_t(cfg, recognizer):
    goals = synthesize("the letter T", cfg)
    _check(goals, cfg)
    assert recognizer.score(goals, "T") > 0.9
    # Open strokes get lanes, not a fill: the bar's goals stand in several rows side by side.
    bar = goals[goals[:, 1] > goals[:, 1].max() - 3.0]
    assert len(np.unique(bar[:, 1].round(2))) >= 5


def test_a_short_word_is_drawn_bold_and_every_letter_reads(cfg, recognizer):
    goals = synthesize("the word ROS", cfg)
    _check(goals, cfg)
    assert min(word_letter_scores(goals, "ROS", recognizer)) > 0.9


def test_a_word_whose_lanes_would_merge_or_thicken_its_letters_is_refused_saying_why(cfg):
    with pytest.raises(ShapeDoesNotFit, match=r"use at most \d+ robots.*lanes thick.*(thick|parts|opening)"):
        synthesize("the word HELLO", cfg)


def test_the_outline_alone_cannot_hold_k_and_max_lanes_1_never_fills_or_thickens(cfg):
    strokes = _world_strokes("a heart", cfg)
    with pytest.raises(ShapeDoesNotFit) as info:      # drawn 3 lanes thick: 683 robots at most
        resample_to_k(strokes, K, cfg.min_spacing, max_scale=cfg.arena_limit / (cfg.half_width - cfg.margin),
                      max_lanes=3, limit=cfg.arena_limit)
    assert info.value.largest_k < K
    for prompt in ("a heart", "the letter T"):
        with pytest.raises(ShapeDoesNotFit):
            synthesize(prompt, SynthConfig(robots=K, half_width=cfg.half_width, max_lanes=1))


def _world_strokes(prompt, cfg):
    from lgpf_pattern_synth.geometry import image_to_world
    return image_to_world(reference_strokes(prompt), cfg.half_width, cfg.margin)


def test_the_fill_judge_fails_a_thick_outline_and_points_outside(cfg):
    reference = reference_strokes("a heart")
    filled = synthesize("a heart", cfg)
    ring = synthesize("a heart", SynthConfig(robots=300, half_width=cfg.half_width))   # 3 lanes hold 300
    assert fill_fidelity(ring, reference).area_coverage < 0.6
    stray = np.vstack([filled[:-20], np.random.default_rng(0).uniform(-cfg.arena_limit, cfg.arena_limit, (20, 2))])
    assert fill_fidelity(stray, reference).outside > 0.0


def test_fill_silhouette_keeps_an_inner_ring_a_hole_and_the_spacing():
    square = np.array([[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0], [-5.0, -5.0]])
    t = np.linspace(0.0, 2 * np.pi, 65)
    circle = np.column_stack((2.0 * np.cos(t), 2.0 * np.sin(t)))
    circle[-1] = circle[0]
    goals = fill_silhouette([square, circle], 300, 0.45, limit=5.0)
    assert goals.shape == (300, 2) and min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)
    r = np.linalg.norm(goals, axis=1)
    chord = 2.0 * np.cos(np.pi / 64)          # the polygon's edges run this close to the centre
    assert not (r < chord - 1e-9).any()                                         # nothing inside the hole
    assert ((r >= chord - 1e-9) & (r <= 2.0 + 1e-9)).sum() >= 20                # its outline drawn
    region = silhouette([square, circle])
    assert np.isclose(region.area, 100.0 - np.pi * 4.0, rtol=0.01)
    lattice = hex_lattice(region, 0.5, (0.0, 0.0))
    assert min_pairwise_distance(lattice) >= 0.5 * (1 - 1e-9)


def test_a_fill_that_cannot_hold_k_says_how_many_it_holds():
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]])
    with pytest.raises(ShapeDoesNotFit, match=r"holds at most \d+ robots") as info:
        fill_silhouette([square], 200, 0.45, limit=1.0)
    largest = info.value.largest_k
    assert 0 < largest < 200
    assert len(fill_silhouette([square], largest, 0.45, limit=1.0)) == largest


@pytest.mark.parametrize("k", [1, 2, 5, 40, 300])
def test_fill_silhouette_gives_exactly_k_at_any_k(k):
    square = np.array([[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0], [-5.0, -5.0]])
    goals = fill_silhouette([square], k, 0.45, limit=5.0)
    assert goals.shape == (k, 2) and np.abs(goals).max() <= 5.0 + 1e-9
    assert min_pairwise_distance(goals) >= 0.45 * (1 - 1e-9)
