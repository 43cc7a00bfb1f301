"""The few array operations the world model needs, for numpy arrays and torch tensors alike.

The dynamics, observation and reward are written once against these helpers, so training (torch)
and the nodes (numpy) run the same code.
"""
from __future__ import annotations

import sys

import numpy as np


class _LazyTorch:
    """torch, imported on first use: the nodes and the bridge run on numpy alone and should not pay
    torch's start-up time and memory. An array can only be a tensor once torch has been imported."""

    def __getattr__(self, name):
        import torch
        return getattr(torch, name)


torch = _LazyTorch()


def is_torch(x) -> bool:
    loaded = sys.modules.get("torch")
    return loaded is not None and isinstance(x, loaded.Tensor)


def pairwise_distances(a, b):
    """Euclidean distances [..., N, M] between points a [..., N, 2] and b [..., M, 2].

    Computed from the coordinate differences rather than the |a|^2 + |b|^2 - 2ab expansion, so that
    numpy and torch agree to rounding and near-ties order the same way.
    """
    if is_torch(a):
        # the non-mm path of cdist is the difference form, without materialising [N, M, 2]
        return torch.cdist(a, b, compute_mode="donot_use_mm_for_euclid_dist")
    diff = a[..., :, None, :] - b[..., None, :, :]
    return np.sqrt(np.einsum("...ij,...ij->...i", diff, diff).reshape(diff.shape[:-1]))


def smallest_k(dist, k: int):
    """Indices [..., N, k] of the k smallest entries along the last axis, smallest first."""
    if is_torch(dist):
        return torch.topk(dist, k, dim=-1, largest=False, sorted=True).indices
    if k < dist.shape[-1]:
        part = np.argpartition(dist, k - 1, axis=-1)[..., :k]
    else:
        part = np.broadcast_to(np.arange(dist.shape[-1]), dist.shape).copy()
    order = np.argsort(np.take_along_axis(dist, part, axis=-1), axis=-1, kind="stable")
    return np.take_along_axis(part, order, axis=-1)


def gather_points(points, index):
    """points [..., M, 2] gathered by index [..., N, k] -> [..., N, k, 2]."""
    if is_torch(points):
        lead = index.shape[:-2]
        n, k = index.shape[-2:]
        m = points.shape[-2]
        flat = index.reshape(*lead, n * k, 1).expand(*lead, n * k, 2)
        return torch.gather(points.expand(*lead, m, 2), -2, flat).reshape(*lead, n, k, 2)
    return np.take_along_axis(points[..., None, :, :], index[..., None], axis=-2)


def concat(parts, axis=-1):
    if is_torch(parts[0]):
        return torch.cat(parts, dim=axis)
    return np.concatenate(parts, axis=axis)


def zeros_like_shape(ref, shape):
    if is_torch(ref):
        return torch.zeros(shape, dtype=ref.dtype, device=ref.device)
    return np.zeros(shape, dtype=ref.dtype)


_constants = {}


def constant_like(ref, key, make):
    """A cached constant array (built by make() as numpy) in the type, dtype and device of ref.

    Steps run millions of times; rebuilding small constant masks each call is measurable.
    """
    device = str(ref.device) if is_torch(ref) else "numpy"
    cache_key = (key, device, str(ref.dtype))
    value = _constants.get(cache_key)
    if value is None:
        value = make()
        value = (torch.as_tensor(value, dtype=ref.dtype, device=ref.device) if is_torch(ref)
                 else value.astype(ref.dtype))
        _constants[cache_key] = value
    return value


def eye_mask_inf(ref, n):
    """An [n, n] array of the reference's type with +inf on the diagonal and 0 elsewhere."""
    return constant_like(ref, ("eye_inf", n), lambda: np.diag(np.full(n, np.inf)))


def clip(x, low, high):
    if is_torch(x):
        return torch.clamp(x, low, high)
    return np.clip(x, low, high)
