"""The message round's array code that ``lower/message_kernels.py`` replaced, kept as the
reference its tests compare against: the best row per group as ``np.lexsort`` picks it."""

import numpy as np
from numpy.typing import NDArray

from ehgrn.lower.messages import run_starts

#: Rows from which ``first_per_group`` filters key by key instead of sorting (measured: the
#: two cross between 500 and 1000 rows).
SORT_BELOW = 512


def first_per_group(groups: NDArray[np.int64], *keys: NDArray) -> NDArray[np.int64]:
    """Index of the best row of each group: rows sorted by ``keys`` (first key most
    significant, ascending, NaN last), the first row of every distinct group value; in
    ascending group order.

    The rows ``np.lexsort`` on (groups, *keys) puts first. From ``SORT_BELOW`` rows on they
    are found without a sort (a multi-key sort costs tens of ms on 20 000 rows): key by key,
    each group keeps only its rows at the group's minimum (one ``minimum.at`` per key over
    a table indexed by group), then the earliest row."""
    count = len(groups)
    if count == 0:
        return np.zeros(0, dtype=np.int64)
    if count < SORT_BELOW:
        order = np.lexsort((*reversed(keys), groups))
        return order[run_starts(groups[order])]
    low, high = int(groups.min()), int(groups.max())
    if low >= 0 and high < 4 * count + 1024:
        slots, size = groups, high + 1
    else:  # sparse or negative group values: number them densely, in ascending order
        values, slots = np.unique(groups, return_inverse=True)
        size = len(values)
    rows = np.arange(count)
    for key in keys:
        if len(rows) == 0:
            break
        slot, value = slots[rows], key[rows]
        if value.dtype.kind == "f":
            best = np.full(size, np.nan)
            np.fmin.at(best, slot, value)
            at = best[slot]
            rows = rows[(value == at) | np.isnan(at)]
        else:
            value = value.astype(np.int64, copy=False)
            best = np.full(size, np.iinfo(np.int64).max)
            np.minimum.at(best, slot, value)
            rows = rows[value == best[slot]]
    first = np.full(size, count)
    np.minimum.at(first, slots[rows], rows)
    return first[first < count]
