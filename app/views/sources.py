"""Sending a view's new data to the page: only the columns whose values changed, in place."""
from __future__ import annotations

from collections.abc import Collection

import numpy as np
from bokeh.models import ColumnDataSource


def same_values(a, b) -> bool:
    """Whether columns (or cells) ``a`` and ``b`` hold the same values (NaN equal to NaN): NumPy arrays
    of one shape, or lists of such cells."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape
                and np.array_equal(a, b, equal_nan=a.dtype.kind == "f" and b.dtype.kind == "f"))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_values(x, y) for x, y in zip(a, b))
    return a == b


def _patchable(column, new) -> bool:
    """Whether ``column`` can take the values of ``new`` in place (same length and kind; a NumPy
    column writeable, 1-D and of ``new``'s dtype)."""
    if isinstance(column, np.ndarray):
        return (isinstance(new, np.ndarray) and column.flags.writeable and column.ndim == 1
                and column.shape == new.shape and column.dtype == new.dtype)
    return isinstance(column, list) and isinstance(new, list) and len(column) == len(new)


def replace_data(source: ColumnDataSource, data: dict, *, legend_columns: Collection[str] = ()) -> None:
    """Give ``source`` the columns ``data`` (NumPy arrays, or lists, of one length), sending only what
    changed.

    If ``data`` has the source's columns and length, the columns whose values changed are patched
    in place, all in one patch (an unchanged column, such as the time axis of a run as long as the
    one before, is not sent; nothing is sent if nothing changed): BokehJS then updates the glyphs
    without a change of the source, on which it would rebuild every legend that lists one of the
    source's renderers. Otherwise, or if a column in ``legend_columns`` changed, ``data`` replaces
    the source's data.

    Parameters
    ----------
    source : ColumnDataSource
        The source to update (a patch writes into its columns).
    data : dict of str to (n,) array or list
        The new columns.
    legend_columns : collection of str
        Columns that name legend entries (a renderer's ``legend_field``): when one of them changes,
        the legend must be rebuilt, so the data is replaced.
    """
    old = source.data
    n = len(next(iter(data.values()), ()))
    if not (n > 0 and set(old) == set(data) and all(_patchable(old[k], v) for k, v in data.items())):
        source.data = data
        return
    changed = {k: v for k, v in data.items() if not same_values(old[k], v)}
    if any(k in changed for k in legend_columns):
        source.data = data
    elif changed:
        source.patch({k: [(slice(0, n), v)] for k, v in changed.items()})
