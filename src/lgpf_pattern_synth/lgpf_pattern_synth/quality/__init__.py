"""How good a synthesized pattern is: the paper's CLIP score (clip_score), an offline
letter-recognisability score (letters), and geometric fidelity to a built-in reference outline
(fidelity). Each module imports its heavy dependency (transformers, onnxruntime) only when used."""
from .fidelity import Fidelity, fidelity, outline_distance, reference_samples
from .render import box_image, box_image_array, fit_to_image

__all__ = ["Fidelity", "fidelity", "outline_distance", "reference_samples", "box_image", "box_image_array", "fit_to_image"]
