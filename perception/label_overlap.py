"""Overlap of two labellings of the same samples (points of a cloud, pixels of a map).

:func:`label_iou` is the intersection over union of every (true label, predicted label) pair,
from one joint histogram of the labels: used to score tabletop object segmentation per point
(:mod:`perception.tabletop.evaluation`) and room segmentation per pixel
(:mod:`perception.floorplan.evaluation`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["label_iou"]


def label_iou(
    pred: np.ndarray, true: np.ndarray, *, background: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """IoU between each true and each predicted label; returns (iou (T, P), true ids, pred ids).

    ``background``: the label that is no object or room; default None, every negative label.
    Both arrays have the same shape (checked by the callers, which name their inputs).
    """
    pred = np.asarray(pred, dtype=np.int64)
    true = np.asarray(true, dtype=np.int64)
    t_in = true >= 0 if background is None else true != background
    p_in = pred >= 0 if background is None else pred != background
    t_ids = np.unique(true[t_in])
    p_ids = np.unique(pred[p_in])
    ti = np.searchsorted(t_ids, true)
    pi = np.searchsorted(p_ids, pred)
    both = t_in & p_in
    inter = np.bincount(
        ti[both] * len(p_ids) + pi[both], minlength=len(t_ids) * len(p_ids)
    ).reshape(len(t_ids), len(p_ids))
    t_size = np.bincount(ti[t_in], minlength=len(t_ids))
    p_size = np.bincount(pi[p_in], minlength=len(p_ids))
    union = t_size[:, None] + p_size[None, :] - inter
    iou = np.where(union > 0, inter / np.maximum(union, 1), 0.0)
    return iou, t_ids, p_ids
