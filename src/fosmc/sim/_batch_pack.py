"""Packing a batch's per-run arrays run-first, as the compiled batch loops read them."""

from __future__ import annotations

import numpy as np

__all__ = ["law_arrays", "padded", "stack"]


def stack(name: str, arrays: list[np.ndarray]) -> np.ndarray:
    """The per-run ``arrays`` stacked run-first; differing shapes are refused, by ``name``."""
    shapes = {a.shape for a in arrays}
    if len(shapes) > 1:
        raise ValueError(f"{name} must have one shape in every run of a batch, got "
                         f"{sorted(shapes)}")  # fmt: skip
    return np.ascontiguousarray(np.stack(arrays))


def padded(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """1-D arrays of any lengths as (B, longest), zero-padded, and their lengths."""
    lens = np.array([a.shape[0] for a in arrays], dtype=np.int64)
    out = np.zeros((len(arrays), max(1, int(lens.max()))))
    for b, a in enumerate(arrays):
        out[b, : a.shape[0]] = a
    return out, lens


def law_arrays(label: str, per_run: list[tuple]) -> tuple[tuple, np.ndarray, tuple]:
    """One of ``LawOps.const``/``state`` of every run: stacked arrays, 1-D lengths, ndims."""
    count = {len(p) for p in per_run}
    if len(count) > 1:
        raise ValueError(f"the controllers' {label} hold {sorted(count)} arrays: one law needs "
                         "one layout")  # fmt: skip
    packed, lens, ndims = [], [], []
    for j in range(len(per_run[0])):
        arrays = [np.ascontiguousarray(p[j], dtype=float) for p in per_run]
        nd = {a.ndim for a in arrays}
        if len(nd) > 1:
            raise ValueError(f"{label}[{j}] has {sorted(nd)} dimensions across the runs")
        if arrays[0].ndim == 1:
            a, n = padded(arrays)
        else:
            a, n = stack(f"{label}[{j}]", arrays), np.zeros(len(arrays), dtype=np.int64)
        packed.append(a)
        lens.append(n)
        ndims.append(arrays[0].ndim)
    width = max(1, len(lens))
    L = np.zeros((len(per_run), width), dtype=np.int64)
    for j, n in enumerate(lens):
        L[:, j] = n
    return tuple(packed), L, tuple(ndims)
