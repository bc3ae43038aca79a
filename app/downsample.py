"""Min-max decimation of long time series for display."""
from __future__ import annotations

import numpy as np

MAX_POINTS = 1200          # about two points per pixel column of a plot


def minmax_decimate(t: np.ndarray, columns: dict[str, np.ndarray],
                    max_points: int = MAX_POINTS) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Decimate series sharing the time axis ``t`` to about ``max_points`` points.

    The samples are cut into ``max_points / 2`` buckets; each bucket keeps its
    minimum and maximum, in the order they occur, at the bucket's first and
    last time. Steps, spikes and the noise envelope survive, unlike a stride.

    Parameters
    ----------
    t : (n,) array
        Common sample times.
    columns : dict of str to (n,) array
        Series to decimate; NaN is allowed (an all-NaN bucket stays NaN).
    max_points : int
        Upper bound on the returned length (series shorter than it are returned unchanged).

    Returns
    -------
    t_out : (m,) array
    columns_out : dict of str to (m,) array
    """
    n = len(t)
    if n <= max_points:
        return t, columns
    buckets = max_points // 2
    width = -(-n // buckets)                     # ceil: every sample lands in a bucket
    pad = buckets * width - n
    idx = np.minimum(np.arange(buckets * width), n - 1).reshape(buckets, width)
    t_out = np.empty(2 * buckets)
    t_out[0::2] = t[idx[:, 0]]
    t_out[1::2] = t[idx[:, -1]]
    if pad:
        t_out[-1] = t[-1]
    names = list(columns)
    Y = np.column_stack([np.asarray(columns[k], dtype=float) for k in names])[idx]   # (buckets, width, k)
    nan = np.isnan(Y)
    i_min = np.argmin(np.where(nan, np.inf, Y), axis=1)                              # (buckets, k)
    i_max = np.argmax(np.where(nan, -np.inf, Y), axis=1)
    rows, cols = np.arange(buckets)[:, None], np.arange(len(names))[None, :]
    out = np.empty((2 * buckets, len(names)))
    out[0::2] = Y[rows, np.minimum(i_min, i_max), cols]
    out[1::2] = Y[rows, np.maximum(i_min, i_max), cols]
    return t_out, {k: out[:, j] for j, k in enumerate(names)}
