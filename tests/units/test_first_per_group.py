"""``first_per_group`` (``message_arrays``: the reference of the message kernels' tests) on 512
rows or more, where it finds the best rows without a sort: it must give the rows its
docstring defines, those ``np.lexsort`` on (groups, *keys) puts first in each group (first
key most significant, ascending, NaN last)."""

import numpy as np
import pytest

from .message_arrays import SORT_BELOW, first_per_group


def _by_sorting(groups, *keys):
    order = np.lexsort((*reversed(keys), groups))
    ordered = groups[order]
    starts = np.flatnonzero(np.r_[True, ordered[1:] != ordered[:-1]])
    return order[starts]


def _keys(rng, count):
    floats = np.round(rng.uniform(0, 5, count))  # many ties
    floats[rng.random(count) < 0.2] = np.nan
    integers = rng.integers(0, 3, count)
    return floats, integers


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dense_groups_give_the_rows_a_sort_would_put_first(seed):
    rng = np.random.default_rng(seed)
    count = 4 * SORT_BELOW
    groups = rng.integers(0, 60, count)
    floats, integers = _keys(rng, count)
    for keys in ((floats,), (integers,), (floats, integers), (integers, floats)):
        assert first_per_group(groups, *keys).tolist() == _by_sorting(groups, *keys).tolist()


def test_sparse_and_negative_groups_give_the_rows_a_sort_would_put_first():
    rng = np.random.default_rng(7)
    count = 3 * SORT_BELOW
    groups = rng.choice(np.array([-5, 3, 10**7, 2 * 10**9]), count)
    floats, integers = _keys(rng, count)
    assert (
        first_per_group(groups, floats, integers).tolist()
        == _by_sorting(groups, floats, integers).tolist()
    )


def test_groups_whose_keys_are_all_nan_keep_their_first_row():
    count = SORT_BELOW
    groups = np.repeat(np.arange(count // 4), 4)
    keys = np.full(count, np.nan)
    keys[::8] = 1.0  # every other group has one known key, at its first row
    keys[1::8] = 0.5  # ... and a better one at its second row
    expected = _by_sorting(groups, keys)
    assert first_per_group(groups, keys).tolist() == expected.tolist()
    assert expected[:2].tolist() == [1, 4]  # group 0: row 1 (0.5); group 1: row 4 (all NaN)


def test_without_keys_the_first_row_of_each_group_in_group_order():
    groups = np.tile([3, 1, 2], SORT_BELOW)
    assert first_per_group(groups).tolist() == [1, 2, 0]
