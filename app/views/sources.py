"""Sending a view's new data to the page: only the columns and the properties whose values changed."""
from __future__ import annotations

from collections.abc import Collection

import numpy as np
from bokeh.model import Model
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
    one before, is not sent; nothing is sent if nothing changed, or if the source stays empty):
    BokehJS then updates the glyphs without a change of the source, on which it would rebuild every
    legend that lists one of the source's renderers. Otherwise, or if a column in ``legend_columns`` changed, ``data`` replaces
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
    if n == 0 and set(old) == set(data) and not any(len(c) for c in old.values()):
        return                                   # empty before and after: nothing to send
    if not (n > 0 and set(old) == set(data) and all(_patchable(old[k], v) for k, v in data.items())):
        source.data = data
        return
    changed = {k: v for k, v in data.items() if not same_values(old[k], v)}
    if any(k in changed for k in legend_columns):
        source.data = data
    elif changed:
        source.patch({k: [(slice(0, n), v)] for k, v in changed.items()})


def own_columns(data: dict) -> dict:
    """This page's copy of the columns ``data`` that pages share (:data:`app.shared.DERIVED`): a patch
    writes into a source's columns in place (an array's values, a list's items), never into shared ones."""
    return {k: v.copy() if isinstance(v, np.ndarray) else list(v) for k, v in data.items()}


def _unchanged(old, new) -> bool:
    """Whether a property holding ``old`` would be given the same value ``new``."""
    if isinstance(old, bool) is not isinstance(new, bool):     # True == 1, yet a flag is not a number
        return False
    try:
        return bool(old == new)
    except (TypeError, ValueError):             # an array, or a value without a plain equality
        return False


def set_changed(model: Model, **props) -> None:
    """Set those of ``props`` that differ from the values ``model`` holds.

    Bokeh validates every value it is given, the same as before or not, and most annotations of a
    view keep their place and text from one run to the next: a redraw's property sets are then
    mostly comparisons.
    """
    changed = {k: v for k, v in props.items() if not _unchanged(getattr(model, k), v)}
    if changed:
        model.update(**changed)
