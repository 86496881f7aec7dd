"""The tournament tree of next events against a plain argmin and a fresh build."""

import numpy as np

from particles import _engine


def _check(tree, et, m):
    # the root is the earliest event, ties to the lowest index, like np.argmin; every
    # inner node is the winner of its two children, as a fresh build makes it
    assert tree[1] == np.argmin(et)
    fresh = np.zeros_like(tree)
    _engine.tree_build(fresh, et.copy())
    np.testing.assert_array_equal(tree[1:], fresh[1:])


def test_tree_update_keeps_the_tournament():
    rng = np.random.default_rng(5)
    m = 64
    n = 45
    # coarse times make ties common, which is where a replay could differ from a build
    et = np.full(m, np.inf)
    et[:n] = rng.integers(0, 20, n).astype(float)
    tree = np.zeros(2 * m, np.int64)
    _engine.tree_build(tree, et)
    _check(tree, et, m)

    @_engine.njit
    def update(tree, et, i, m):
        _engine.tree_update(tree, et, i, m)

    for _ in range(2000):
        i = int(rng.integers(0, n))
        et[i] = float(rng.integers(0, 20)) if rng.random() < 0.9 else np.inf
        update(tree, et, i, m)
        _check(tree, et, m)
