"""Error measures of a numerical pressure field against the exact one."""

from __future__ import annotations

import numpy as np


def relative_errors(p: np.ndarray, p_exact: np.ndarray, mask: np.ndarray, p_ref: float) -> dict:
    """rms and max of |p - p_exact| over ``mask``, relative to ``p_ref`` (Pa).

    Returns NaN entries when the mask is empty, so that an empty region never
    passes for a perfect one.
    """
    err = np.asarray(p, dtype=np.float64)[mask] - np.asarray(p_exact, dtype=np.float64)[mask]
    if err.size == 0:
        return {"rms_error_rel": float("nan"), "max_error_rel": float("nan"), "n_points": 0}
    return {
        "rms_error_rel": float(np.sqrt(np.mean(err**2)) / p_ref),
        "max_error_rel": float(np.max(np.abs(err)) / p_ref),
        "n_points": int(err.size),
    }
