"""Min-max decimation of long time series for display."""
from __future__ import annotations

import numpy as np
from numba import njit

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
    lo = np.minimum(np.arange(buckets) * width, n - 1)          # each bucket's first and last sample
    last = np.minimum(np.arange(1, buckets + 1) * width - 1, n - 1)
    t_out = np.empty(2 * buckets)
    t_out[0::2], t_out[1::2] = t[lo], t[last]
    return t_out, {k: _minmax(np.asarray(y, dtype=float), buckets, width) for k, y in columns.items()}


# not cached on disk: the package is imported as ``app`` in the tree and as ``ftc_dashboard`` when
# installed (a notebook), and numba's cache refers to the module by the name that compiled it
@njit
def _minmax(y, buckets, width):
    """Per bucket of ``width`` samples of ``y`` (the last one cut at ``n``; past ``n``, the last
    sample): its minimum and maximum, the earlier first. NaN is skipped; an all-NaN bucket gives
    NaN. One pass over the data, with the comparisons alone in the loop (NaN fails both)."""
    n = len(y)
    out = np.empty(2 * buckets)
    for b in range(buckets):
        lo = min(b * width, n - 1)
        hi = max(min((b + 1) * width, n), lo + 1)
        i_min = i_max = -1
        y_min, y_max = np.inf, -np.inf
        for i in range(lo, hi):
            v = y[i]
            if v < y_min:
                y_min, i_min = v, i
            if v > y_max:
                y_max, i_max = v, i
        if i_min < 0 or i_max < 0:                   # all NaN or all infinite: the first number, else NaN
            first = lo
            while first < hi - 1 and np.isnan(y[first]):
                first += 1
            i_min = first if i_min < 0 else i_min
            i_max = first if i_max < 0 else i_max
        out[2 * b] = y[min(i_min, i_max)]
        out[2 * b + 1] = y[max(i_min, i_max)]
    return out
