"""Frontier cells and clusters on hand-built beliefs, and their defining invariants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rasls.mapping import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    GridGeometry,
    frontier_clusters,
    frontier_mask,
)

F, U = FREE, UNKNOWN


def belief_of(rows: list[str]) -> np.ndarray:
    """'.' free, '#' occupied, '?' unknown."""
    code = {".": FREE, "#": OCCUPIED, "?": UNKNOWN}
    return np.array([[code[ch] for ch in row] for row in rows], dtype=np.uint8)


def test_frontier_is_the_free_column_next_to_unknown() -> None:
    b = belief_of([
        "...??",
        "...??",
        "..#??",
        "...??",
    ])
    expected = np.zeros(b.shape, dtype=bool)
    expected[[0, 1, 3], 2] = True  # (2, 2) is occupied, not a frontier
    np.testing.assert_array_equal(frontier_mask(b), expected)


def test_four_versus_eight_neighbourhood() -> None:
    b = belief_of([
        "?#.",
        "#..",
        "...",
    ])
    assert not frontier_mask(b).any()  # (1, 1) touches unknown only diagonally
    eight = frontier_mask(b, neighbourhood=8)
    assert np.argwhere(eight).tolist() == [[1, 1]]
    with pytest.raises(ValueError, match="neighbourhood"):
        frontier_mask(b, neighbourhood=6)


def test_grid_edge_is_not_unknown() -> None:
    assert not frontier_mask(np.full((4, 5), F, dtype=np.uint8)).any()
    assert not frontier_mask(np.full((4, 5), U, dtype=np.uint8)).any()


def test_clusters_sorted_by_size_with_exact_cells_and_centroids() -> None:
    b = belief_of([
        "?????????",
        ".........",
        "#########",
        ".......#?",
        ".......#?",
        "........?",
    ])
    grid = GridGeometry(0.0, 0.0, 0.1, *b.shape)
    clusters = frontier_clusters(b, grid)
    assert [c.size for c in clusters] == [9, 1]
    top, side = clusters
    assert top.cells_rc.tolist() == [[1, c] for c in range(9)]
    np.testing.assert_allclose(top.centroid_rc, [1.0, 4.0])
    np.testing.assert_allclose(top.centroid_xy, [0.45, 0.15])
    assert top.anchor_rc.tolist() == [1, 4]
    np.testing.assert_allclose(top.anchor_xy, [0.45, 0.15])
    assert side.cells_rc.tolist() == [[5, 7]]
    assert [c.size for c in frontier_clusters(b, grid, min_size_cells=2)] == [9]
    assert frontier_clusters(b, grid, min_size_cells=10) == []


def test_a_diagonal_frontier_is_one_cluster_and_the_anchor_lies_on_it() -> None:
    b = belief_of([
        "..??",
        "...?",
        "#...",
        "##..",
    ])
    grid = GridGeometry(0.0, 0.0, 0.1, *b.shape)
    clusters = frontier_clusters(b, grid)
    assert len(clusters) == 1
    (cluster,) = clusters
    assert cluster.cells_rc.tolist() == [[0, 1], [1, 2], [2, 3]]
    assert cluster.anchor_rc.tolist() in cluster.cells_rc.tolist()


def test_no_frontier_no_clusters_and_shape_check() -> None:
    b = np.full((3, 3), F, dtype=np.uint8)
    assert frontier_clusters(b, GridGeometry(0.0, 0.0, 0.1, 3, 3)) == []
    with pytest.raises(ValueError, match="shape"):
        frontier_clusters(b, GridGeometry(0.0, 0.0, 0.1, 4, 3))


def reference_frontier(b: np.ndarray, neighbourhood: int) -> np.ndarray:
    h, w = b.shape
    offsets = [(-1, 0), (1, 0), (0, -1), (0, 1)]
    if neighbourhood == 8:
        offsets += [(-1, -1), (-1, 1), (1, -1), (1, 1)]
    out = np.zeros(b.shape, dtype=bool)
    for r in range(h):
        for c in range(w):
            if b[r, c] != F:
                continue
            out[r, c] = any(0 <= r + dr < h and 0 <= c + dc < w and b[r + dr, c + dc] == U
                            for dr, dc in offsets)
    return out


beliefs = arrays(np.uint8, st.tuples(st.integers(1, 14), st.integers(1, 14)),
                 elements=st.sampled_from([UNKNOWN, FREE, OCCUPIED]))


@settings(max_examples=150, deadline=None)
@given(b=beliefs, neighbourhood=st.sampled_from([4, 8]))
def test_property_frontier_cells_are_free_with_an_unknown_neighbour(b, neighbourhood) -> None:
    mask = frontier_mask(b, neighbourhood)
    np.testing.assert_array_equal(mask, reference_frontier(b, neighbourhood))
    assert (b[mask] == F).all()


@settings(max_examples=150, deadline=None)
@given(b=beliefs, min_size=st.integers(1, 4))
def test_property_clusters_partition_the_frontier(b, min_size) -> None:
    grid = GridGeometry(0.0, 0.0, 0.05, *b.shape)
    mask = frontier_mask(b)
    clusters = frontier_clusters(b, grid, min_size_cells=min_size)
    sizes = [c.size for c in clusters]
    assert sizes == sorted(sizes, reverse=True)
    assert all(s >= min_size for s in sizes)
    seen = np.zeros(b.shape, dtype=int)
    for c in clusters:
        assert c.cells_rc.shape == (c.size, 2)
        seen[c.cells_rc[:, 0], c.cells_rc[:, 1]] += 1
        np.testing.assert_allclose(c.centroid_rc, c.cells_rc.mean(axis=0))
        assert mask[c.anchor_rc[0], c.anchor_rc[1]]
    assert seen.max(initial=0) <= 1  # disjoint
    assert (mask[seen == 1]).all()
    if min_size == 1:
        np.testing.assert_array_equal(seen == 1, mask)  # and covering
