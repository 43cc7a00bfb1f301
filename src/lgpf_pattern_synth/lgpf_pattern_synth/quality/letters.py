"""Offline letter and digit recognisability: RapidOCR's text-recognition network (PP-OCRv4,
shipped inside the `rapidocr-onnxruntime` package, no download) reads a picture of the pattern in
which the boxes are merged towards strokes (min-filter, then blur); the score is the probability
it gives the intended capital letter among A-Z, or the intended digit among 0-9.

The network emits a per-column distribution over ~6600 symbols (CTC). Restricted to blank + the
alphabet (A-Z for a letter, 0-9 for a digit: a letter is not marked down for looking like a
digit, O and 0), the probability of reading exactly the one-symbol string "X" is summed over all
CTC alignments (blank* X+ blank*), and normalised over the alphabet: score(X) = P(X) / sum_Y P(Y).
"""
import functools
import os
import string

import numpy as np

from ..image_frame import BOX_PX, IMAGE_SIZE
from .render import box_image_array, fit_to_image, median_spacing

LETTERS = string.ascii_uppercase
DIGITS = string.digits
REC_HEIGHT = 48           # the network's input height (rapidocr config rec_img_shape)
# Chosen once on the built-in letters (K = 15, 20, 30) and random scatter; the score is sensitive
# to them by a few hundredths near the top, so compare numbers made with the same settings.
STROKE_FRACTION = 0.8     # merged box side / median box spacing
BLUR_FRACTION = 0.15      # blur radius / merged box side
INSTALL_HINT = "install the optional extra: pip install -r requirements-llm.txt"


class OCRUnavailable(RuntimeError):
    """The recognition model (package rapidocr-onnxruntime) or onnxruntime is missing."""


def _model_path():
    try:
        import rapidocr_onnxruntime
    except ImportError as exc:
        raise OCRUnavailable(f"rapidocr-onnxruntime is missing ({exc}); {INSTALL_HINT}") from exc
    path = os.path.join(os.path.dirname(rapidocr_onnxruntime.__file__), "models",
                        "ch_PP-OCRv4_rec_infer.onnx")
    if not os.path.isfile(path):
        raise OCRUnavailable(f"the recognition model {path} is not in the installed package; "
                             f"reinstall rapidocr-onnxruntime==1.4.4")
    return path


class LetterRecognizer:
    """Reads one capital letter from a box pattern; one CPU thread."""

    def __init__(self, model_path=None):
        try:
            import onnxruntime as ort
        except ImportError as exc:
            raise OCRUnavailable(f"onnxruntime is missing ({exc}); {INSTALL_HINT}") from exc
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1
        opts.inter_op_num_threads = 1
        opts.log_severity_level = 3
        self.session = ort.InferenceSession(model_path or _model_path(), opts,
                                            providers=["CPUExecutionProvider"])
        chars = self.session.get_modelmeta().custom_metadata_map["character"].splitlines()
        # rapidocr's CTC decoder: index 0 is blank, then the dictionary, then a space.
        vocab = ["<blank>"] + chars + [" "]
        self._columns = {alphabet: np.array([0] + [vocab.index(c) for c in alphabet])
                         for alphabet in (LETTERS, DIGITS)}
        self._input = self.session.get_inputs()[0].name

    @staticmethod
    def stroke_image(points, image_points=False):
        """The network's input picture: the pattern's box image with the boxes merged towards
        strokes, on a square white crop with the glyph centred.

        A min-filter of size s on the 20 px box picture is the same as drawing each box s - 1 px
        wider, which is what is done here: boxes of side STROKE_FRACTION x the median box spacing,
        then a Gaussian blur, so neighbours along a stroke are joined by grey. (Boxes grown until
        they touch make strokes as thick as the spacing, which reads worse at small K.)
        points: world goals (y up), or image points when image_points=True."""
        from PIL import Image, ImageFilter
        pts = fit_to_image(points, flip_y=not image_points)
        gap = median_spacing(pts)
        side = BOX_PX if not np.isfinite(gap) else max(BOX_PX, STROKE_FRACTION * gap)
        # The picture has room for every box and its blur on each side: fit_to_image leaves a
        # margin of (IMAGE_SIZE - SPAN_PX) / 2 = 34 px, and the boxes of 10-12 goals are wider than
        # twice that, so a border there would cut the outer strokes thinner than the inner ones.
        border = int(np.ceil(side))
        img = Image.fromarray(box_image_array(pts + border, size=IMAGE_SIZE + 2 * border, box=side))
        img = img.filter(ImageFilter.GaussianBlur(radius=max(1.0, BLUR_FRACTION * side)))
        arr = np.asarray(img)
        ink = np.argwhere(arr < 128)
        if len(ink) == 0:
            return img
        (y0, x0), (y1, x1) = ink.min(axis=0), ink.max(axis=0) + 1
        h, w = y1 - y0, x1 - x0
        full = max(h, w)
        pad = int(0.15 * full) + 2
        # A square white canvas with the glyph centred: in a text line letters fill the height.
        canvas = Image.new("L", (full + 2 * pad, full + 2 * pad), 255)
        canvas.paste(img.crop((x0, y0, x1, y1)), (pad + (full - w) // 2, pad + (full - h) // 2))
        return canvas

    def letter_probabilities(self, points, image_points=False, alphabet=LETTERS):
        """Dict symbol -> probability (sums to 1) for the pattern read as one symbol of the
        alphabet (LETTERS: one capital letter; DIGITS: one digit)."""
        img = self.stroke_image(points, image_points)
        width = max(REC_HEIGHT, int(round(img.width * REC_HEIGHT / img.height)))
        img = img.resize((width, REC_HEIGHT)).convert("RGB")
        x = np.asarray(img, dtype=np.float32).transpose(2, 0, 1) / 255.0
        x = ((x - 0.5) / 0.5)[None]
        probs = self.session.run(None, {self._input: x})[0][0]      # [T, vocab]
        q = probs[:, self._columns[alphabet]].astype(np.float64)    # [T, 1 + symbols]
        q /= np.maximum(q.sum(axis=1, keepdims=True), 1e-30)
        logp = _ctc_single_symbol_logprob(np.log(np.maximum(q, 1e-30)))
        p = np.exp(logp - logp.max())
        p /= p.sum()
        return dict(zip(alphabet, p.tolist()))

    def score(self, points, letter, image_points=False):
        """Probability that the pattern reads as `letter` (one of A-Z among the letters, or one
        of 0-9 among the digits)."""
        letter = letter.upper()
        if len(letter) != 1 or letter not in LETTERS + DIGITS:
            raise ValueError(f"letter must be one of A-Z or 0-9, got {letter!r}")
        alphabet = DIGITS if letter in DIGITS else LETTERS
        return self.letter_probabilities(points, image_points, alphabet)[letter]

    def read(self, points, image_points=False, alphabet=LETTERS):
        """(most likely symbol of the alphabet, its probability)."""
        probs = self.letter_probabilities(points, image_points, alphabet)
        best = max(probs, key=probs.get)
        return best, probs[best]


def _ctc_single_symbol_logprob(logq):
    """log P(label = one symbol s) for every symbol s, by the CTC forward pass over the states
    (leading blanks, s, trailing blanks). logq: [T, 1 + S], column 0 the blank."""
    blank, sym = logq[:, 0], logq[:, 1:]
    lead = 0.0                                   # log prob of all blanks so far
    on = np.full(sym.shape[1], -np.inf)          # in the symbol (possibly repeated)
    tail = np.full(sym.shape[1], -np.inf)        # blanks after the symbol
    for t in range(logq.shape[0]):
        tail = np.logaddexp(on, tail) + blank[t]
        on = np.logaddexp(lead, on) + sym[t]
        lead = lead + blank[t]
    return np.logaddexp(on, tail)


@functools.lru_cache(maxsize=1)
def default_recognizer():
    return LetterRecognizer()


def letter_score(points, letter, image_points=False):
    """Probability that the pattern reads as `letter`, with the shared recognizer."""
    return default_recognizer().score(points, letter, image_points)
