"""The paper's CLIP score (Table II): the pattern drawn as the paper's black boxes on a white
image of the image frame (render.box_image), the text "Some black boxes arranged in the outline of {shape}" against four negative
shapes drawn from common shapes and capital letters, and the softmax probability CLIP gives the
true text.

Weights are not shipped and hubs are unreachable: point LGPF_CLIP_WEIGHTS (or --clip-weights) at a
local directory holding a transformers CLIP checkpoint (config.json, the weights, the tokenizer
and preprocessor files), e.g. openai/clip-vit-large-patch14-336 (the authors' ViT-L/14@336px)
saved with save_pretrained. open_clip is not used: it needs torchvision, whose PyPI wheels are
CUDA builds that do not load against the CPU torch this project pins.
"""
import os

import numpy as np

from .render import box_image, fit_to_image

TEXT_TEMPLATE = "Some black boxes arranged in the outline of {shape}"
NEGATIVES_PER_IMAGE = 4
COMMON_SHAPES = ("a circle", "an ellipse", "a square", "a rectangle", "a triangle", "a pentagon",
                 "a hexagon", "a star", "a heart", "a drop", "a cross", "an arrow", "a line",
                 "a spiral", "a diamond", "a crescent moon")
CAPITAL_LETTERS = tuple(f"the letter {chr(c)}" for c in range(ord("A"), ord("Z") + 1))
NEGATIVE_POOL = COMMON_SHAPES + CAPITAL_LETTERS
WEIGHTS_ENV = "LGPF_CLIP_WEIGHTS"
INSTALL_HINT = "install the optional extra: pip install -r requirements-llm.txt"


class ClipUnavailable(RuntimeError):
    """CLIP cannot be scored: no weights configured, unreadable weights, or transformers missing."""


class ClipWeightsMissing(ClipUnavailable):
    """No CLIP weights are configured."""


def configured_weights(weights=None):
    """The weights directory from the argument or $LGPF_CLIP_WEIGHTS; raises ClipWeightsMissing."""
    weights = weights or os.environ.get(WEIGHTS_ENV)
    if not weights:
        raise ClipWeightsMissing(
            f"no CLIP weights configured: set {WEIGHTS_ENV} (or pass --clip-weights) to a local "
            f"transformers CLIP checkpoint directory, e.g. openai/clip-vit-large-patch14-336 saved "
            f"with save_pretrained (the paper's ViT-L/14@336px); the CLIP score is skipped")
    if not os.path.isdir(weights):
        raise ClipUnavailable(f"CLIP weights {weights!r} is not a directory (need config.json, "
                              f"weights, tokenizer and preprocessor files from save_pretrained)")
    return weights


def shape_text(shape):
    return TEXT_TEMPLATE.format(shape=shape)


def draw_negatives(true_shape, rng, k=NEGATIVES_PER_IMAGE, pool=NEGATIVE_POOL):
    """k distinct negative shapes from the pool, never the true one."""
    key = true_shape.strip().lower()
    candidates = [s for s in pool if s.lower() != key]
    idx = rng.choice(len(candidates), size=k, replace=False)
    return [candidates[i] for i in idx]


class ClipScorer:
    """Scores box patterns with a local CLIP checkpoint (CPU)."""

    def __init__(self, weights=None):
        path = configured_weights(weights)
        try:
            import torch
            from transformers import CLIPModel, CLIPTokenizer
            try:
                from transformers import CLIPImageProcessorPil as ImageProcessor
            except ImportError:      # older transformers: the PIL/numpy processor is the default
                from transformers import CLIPImageProcessor as ImageProcessor
        except ImportError as exc:
            raise ClipUnavailable(f"transformers/torch missing ({exc}); {INSTALL_HINT}") from exc
        try:
            self.model = CLIPModel.from_pretrained(path, local_files_only=True).eval()
            self.tokenizer = CLIPTokenizer.from_pretrained(path, local_files_only=True)
            self.processor = ImageProcessor.from_pretrained(path, local_files_only=True)
        except (OSError, ValueError) as exc:
            raise ClipUnavailable(f"cannot load CLIP weights from {path}: {exc}") from exc
        self._torch = torch
        self.weights = path

    def probabilities(self, image, texts):
        """Softmax over texts of CLIP's image-text similarity: np.ndarray [len(texts)]."""
        torch = self._torch
        tokens = self.tokenizer(list(texts), padding=True, return_tensors="pt")
        pixels = self.processor(images=[image], return_tensors="pt")["pixel_values"]
        with torch.no_grad():
            out = self.model(input_ids=tokens["input_ids"], attention_mask=tokens["attention_mask"],
                             pixel_values=pixels)
        return out.logits_per_image.softmax(dim=-1)[0].double().numpy()

    def score(self, points, shape, rng=None, negatives=None, image_points=False):
        """Probability of "…outline of {shape}" against 4 negatives for the pattern `points`
        (world goals, y up; or image points with image_points=True)."""
        rng = rng if rng is not None else np.random.default_rng(0)
        negatives = list(negatives) if negatives is not None else draw_negatives(shape, rng)
        image = box_image(fit_to_image(points, flip_y=not image_points))
        probs = self.probabilities(image, [shape_text(shape)] + [shape_text(n) for n in negatives])
        return float(probs[0])
