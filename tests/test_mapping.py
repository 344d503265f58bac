"""Occupancy grid, semantic layer and SLAM interface: worked examples and invariants."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from rasls.config import MappingConfig
from rasls.mapping import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    DeadReckoningSlam,
    GridGeometry,
    LidarScan,
    OccupancyGrid,
    OracleSlam,
    SemanticLayer,
    compose_pose,
    relative_pose,
    segment_cells,
)

CFG = MappingConfig()


def grid_01(rows: int = 10, cols: int = 20) -> tuple[GridGeometry, MappingConfig]:
    """A grid of 0.1 m cells from the origin, and the matching mapping config."""
    return GridGeometry(0.0, 0.0, 0.1, rows, cols), MappingConfig(resolution_m=0.1)


def expected_belief(log_odds: np.ndarray, cfg: MappingConfig) -> np.ndarray:
    out = np.full(log_odds.shape, UNKNOWN, dtype=np.uint8)
    out[log_odds < cfg.free_threshold] = FREE
    out[log_odds > cfg.occupied_threshold] = OCCUPIED
    return out


# ---------------------------------------------------------------- occupancy: worked examples


def test_single_beam_along_x_marks_free_cells_and_one_hit() -> None:
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    # Sensor in cell (row 5, col 2); a 1.0 m beam along +x ends at x = 1.25, in column 12.
    ogm.insert_scan(np.array([0.25, 0.55, 0.0]), np.array([1.0]), np.array([0.0]), 3.5)
    expected = np.full(grid.shape, UNKNOWN, dtype=np.uint8)
    expected[5, 2:12] = FREE
    expected[5, 12] = OCCUPIED
    np.testing.assert_array_equal(ogm.belief(), expected)
    lo = np.zeros(grid.shape, dtype=np.float32)
    lo[5, 2:12] = cfg.log_odds_miss
    lo[5, 12] = cfg.log_odds_hit
    np.testing.assert_allclose(ogm.log_odds, lo)
    assert ogm.changed_window == (slice(5, 6), slice(2, 13))


def test_hit_offset_puts_a_short_return_into_the_wall_cell_behind_it() -> None:
    """A wall face on the cell boundary x = 1.0 m (column 10 is the wall's first cell), seen
    from x = 0.25 m; range noise reads 0.74 m instead of 0.75, an end point at x = 0.99, in the
    free column 9 in front of the wall. Taken 0.02 m farther (x = 1.01) it lands in column 10,
    and column 9 is crossed: a miss."""
    grid = GridGeometry(0.0, 0.0, 0.1, 10, 20)
    pose, ranges, angles = np.array([0.25, 0.55, 0.0]), np.array([0.74]), np.array([0.0])
    plain = OccupancyGrid(grid, MappingConfig(resolution_m=0.1, hit_offset_m=0.0))
    plain.insert_scan(pose, ranges, angles, 3.5)
    assert plain.belief()[5, 9] == OCCUPIED and plain.belief()[5, 10] == UNKNOWN
    offset = OccupancyGrid(grid, MappingConfig(resolution_m=0.1, hit_offset_m=0.02))
    offset.insert_scan(pose, ranges, angles, 3.5)
    assert offset.belief()[5, 9] == FREE and offset.belief()[5, 10] == OCCUPIED
    assert offset.log_odds[5, 10] == pytest.approx(MappingConfig().log_odds_hit)
    # No-return beams are not moved: they still mark free space up to the maximum range.
    offset.insert_scan(pose, np.array([np.inf]), angles, 0.5)
    assert offset.changed_window == (slice(5, 6), slice(2, 8))
    with pytest.raises(ValueError, match="hit_offset_m"):
        MappingConfig(hit_offset_m=-0.01)


def test_per_beam_update_lets_the_beams_that_crossed_a_cell_outvote_a_short_return() -> None:
    """A wall face on x = 1.0 m (column 10) seen from x = 0.25 m by four beams along +x; range
    noise makes one of them read 0.74 m (end point x = 0.99, the free column 9) and the others
    0.76-0.78 m (column 10). Per cell, the short return makes column 9 a hit (+0.85, OCCUPIED).
    Per beam, column 9 gets one hit and three misses (0.85 - 3 x 0.4 = -0.35, FREE), column 10
    three hits (2.55) and columns 2-8 four misses each (-1.6). The increments and thresholds are
    set here, so the hand sums do not depend on the defaults."""
    grid = GridGeometry(0.0, 0.0, 0.1, 10, 20)
    pose, angles = np.array([0.25, 0.55, 0.0]), np.zeros(4)
    ranges = np.array([0.76, 0.77, 0.74, 0.78])
    worked = dict(resolution_m=0.1, log_odds_hit=0.85, log_odds_miss=-0.4, log_odds_min=-2.0,
                  log_odds_max=3.5, free_threshold=-0.3, occupied_threshold=0.6)
    per_cell = OccupancyGrid(grid, MappingConfig(**worked))
    per_cell.insert_scan(pose, ranges, angles, 3.5)
    assert per_cell.belief()[5, 9] == OCCUPIED
    assert per_cell.log_odds[5, 9] == pytest.approx(0.85)
    per_beam = OccupancyGrid(grid, MappingConfig(**worked, scan_update="per_beam"))
    per_beam.insert_scan(pose, ranges, angles, 3.5)
    np.testing.assert_allclose(per_beam.log_odds[5, 2:11],
                               [-1.6] * 7 + [0.85 - 1.2, 2.55], rtol=1e-6)
    assert per_beam.belief()[5, 2:11].tolist() == [FREE] * 8 + [OCCUPIED]
    assert np.count_nonzero(per_beam.known_mask()) == 9
    with pytest.raises(ValueError, match="scan_update"):
        MappingConfig(scan_update="per_scan")


@settings(max_examples=40, deadline=None)
@given(x=st.floats(0.3, 1.7), y=st.floats(0.3, 0.7), yaw=st.floats(-math.pi, math.pi),
       ranges=st.lists(st.floats(0.05, 2.5), min_size=1, max_size=12),
       spread=st.floats(0.0, 0.6))
def test_scan_updates_match_hit_and_miss_counts_of_the_beams(
        x: float, y: float, yaw: float, ranges: list[float], spread: float) -> None:
    """Counting each beam's cells by hand (``segment_cells``; the end cell a hit when the beam
    returned, max range 1.9 m): per beam a cell changes by ``hits * hit + misses * miss``, per
    cell by ``hit`` if any beam ended in it, else ``miss``; both clamped."""
    grid = GridGeometry(-2.0, -2.0, 0.1, 50, 60)
    max_range = 1.9
    angles = np.arange(len(ranges)) * spread
    pose = np.array([x, y, yaw])
    hits = np.zeros(grid.shape, dtype=np.int64)
    misses = np.zeros(grid.shape, dtype=np.int64)
    for r, a in zip(ranges, angles, strict=True):
        end = pose[:2] + min(r, max_range) * np.array([math.cos(yaw + a), math.sin(yaw + a)])
        cells = segment_cells(grid, pose[:2], end)
        for row, col in cells[:-1]:
            misses[row, col] += 1
        (hits if r < max_range else misses)[cells[-1][0], cells[-1][1]] += 1
    expected = {"per_beam": hits * CFG.log_odds_hit + misses * CFG.log_odds_miss,
                "per_cell": np.where(hits > 0, CFG.log_odds_hit,
                                     np.where(misses > 0, CFG.log_odds_miss, 0.0))}
    for mode, change in expected.items():
        ogm = OccupancyGrid(grid, MappingConfig(resolution_m=0.1, scan_update=mode))
        ogm.insert_scan(pose, np.array(ranges), angles, max_range)
        np.testing.assert_allclose(ogm.log_odds, np.clip(change, CFG.log_odds_min,
                                                         CFG.log_odds_max), atol=1e-6)
        np.testing.assert_array_equal(ogm.belief(), expected_belief(ogm.log_odds, CFG))


def test_beam_rotated_by_the_pose_yaw_marks_a_column() -> None:
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    # Heading +y (yaw pi/2), beam at angle 0: from row 1 up to the hit in row 6 (y = 0.65).
    ogm.insert_scan(np.array([0.35, 0.15, math.pi / 2]), np.array([0.5]), np.array([0.0]), 3.5)
    assert ogm.belief()[1:6, 3].tolist() == [FREE] * 5
    assert ogm.belief()[6, 3] == OCCUPIED
    assert np.count_nonzero(ogm.known_mask()) == 6


def test_diagonal_traversal_hand_traced() -> None:
    # Cell units (res 1): from (0.5, 0.5) to (2.5, 1.7) the segment crosses x=1 at t=0.25,
    # y=1 at t=0.417 and x=2 at t=0.75, so it visits (0,0), (0,1), (1,1), (1,2).
    grid = GridGeometry(0.0, 0.0, 1.0, 4, 4)
    cells = segment_cells(grid, np.array([0.5, 0.5]), np.array([2.5, 1.7]))
    assert cells.tolist() == [[0, 0], [0, 1], [1, 1], [1, 2]]
    # Exactly through cell corners the walk steps diagonally: the side cells are only touched.
    corner = segment_cells(grid, np.array([0.5, 0.5]), np.array([2.5, 2.5]))
    assert corner.tolist() == [[0, 0], [1, 1], [2, 2]]
    ogm = OccupancyGrid(grid, MappingConfig(resolution_m=1.0))
    ogm.insert_scan(np.array([0.5, 0.5, 0.0]), np.array([math.hypot(2.0, 1.2)]),
                    np.array([math.atan2(1.2, 2.0)]), 10.0)
    b = ogm.belief()
    assert [b[0, 0], b[0, 1], b[1, 1], b[1, 2]] == [FREE, FREE, FREE, OCCUPIED]
    assert np.count_nonzero(b) == 4


@pytest.mark.parametrize("no_return", [np.inf, 0.5, 0.7])
def test_no_return_beams_mark_free_along_the_max_range_but_no_hit(no_return: float) -> None:
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    # Max range 0.5 m from x = 0.25: the segment ends at x = 0.75, in column 7.
    ogm.insert_scan(np.array([0.25, 0.55, 0.0]), np.array([no_return]), np.array([0.0]), 0.5)
    b = ogm.belief()
    assert b[5, 2:8].tolist() == [FREE] * 6
    assert np.count_nonzero(b == OCCUPIED) == 0
    assert np.count_nonzero(b) == 6


def test_no_return_range_can_be_shortened_or_disabled() -> None:
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    ogm.insert_scan(np.array([0.25, 0.55, 0.0]), np.array([np.inf]), np.array([0.0]), 0.5,
                    no_return_range_m=0.3)
    assert np.flatnonzero(ogm.belief()[5]).tolist() == [2, 3, 4, 5]
    ogm.reset()
    ogm.insert_scan(np.array([0.25, 0.55, 0.0]), np.array([np.inf]), np.array([0.0]), 0.5,
                    no_return_range_m=0.0)
    assert not ogm.known_mask().any()


def test_invalid_readings_are_skipped() -> None:
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    ranges = np.array([np.nan, -np.inf, -1.0, 0.0, 0.05])
    ogm.insert_scan(np.array([0.25, 0.55, 0.0]), ranges, np.zeros(5), 3.5, min_range_m=0.1)
    assert not ogm.known_mask().any()
    assert ogm.changed_window == (slice(0, 0), slice(0, 0))
    assert ogm.scan_count == 1


def test_hit_overrides_misses_and_each_cell_changes_once_per_scan() -> None:
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    # Beam A ends in column 7; beam B passes through column 7 and ends in column 12.
    # Five identical beams C would each cross columns 2..6 again.
    ranges = np.array([0.5, 1.0, 0.5, 0.5, 0.5])
    ogm.insert_scan(np.array([0.25, 0.55, 0.0]), ranges, np.zeros(5), 3.5)
    lo = ogm.log_odds[5]
    np.testing.assert_allclose(lo[2:7], cfg.log_odds_miss)
    assert lo[7] == pytest.approx(cfg.log_odds_hit)
    np.testing.assert_allclose(lo[8:12], cfg.log_odds_miss)
    assert lo[12] == pytest.approx(cfg.log_odds_hit)


def test_log_odds_clamp_after_many_scans() -> None:
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    for _ in range(30):
        ogm.insert_scan(np.array([0.25, 0.55, 0.0]), np.array([1.0]), np.array([0.0]), 3.5)
    assert ogm.log_odds[5, 12] == pytest.approx(cfg.log_odds_max)
    np.testing.assert_allclose(ogm.log_odds[5, 2:12], cfg.log_odds_min)
    # A cell seen occupied and then free keeps voting: enough misses turn it FREE.
    for _ in range(30):
        ogm.insert_scan(np.array([0.25, 0.55, 0.0]), np.array([1.5]), np.array([0.0]), 3.5)
    assert ogm.belief()[5, 12] == FREE
    assert ogm.belief()[5, 17] == OCCUPIED


def test_cells_outside_the_grid_are_ignored() -> None:
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    # A beam leaving the grid through the left edge, and a sensor entirely outside the grid.
    ogm.insert_scan(np.array([0.25, 0.55, math.pi]), np.array([2.0]), np.array([0.0]), 3.5)
    assert ogm.belief()[5, :3].tolist() == [FREE, FREE, FREE]
    assert np.count_nonzero(ogm.known_mask()) == 3
    ogm.insert_scan(np.array([-5.0, -5.0, 0.0]), np.array([1.0]), np.array([0.0]), 3.5)
    assert np.count_nonzero(ogm.known_mask()) == 3
    assert ogm.changed_window == (slice(0, 0), slice(0, 0))
    # A sensor just outside whose beam enters the grid.
    ogm.insert_scan(np.array([-0.15, 0.15, 0.0]), np.array([0.4]), np.array([0.0]), 3.5)
    assert ogm.belief()[1, :4].tolist() == [FREE, FREE, OCCUPIED, UNKNOWN]


def room_ranges(pose: np.ndarray, angles: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Analytic ranges from ``pose`` to the inside of the square ``[lo, hi]^2``."""
    a = pose[2] + angles
    dx, dy = np.cos(a), np.sin(a)
    with np.errstate(divide="ignore"):
        tx = np.where(dx > 0, (hi - pose[0]) / dx, (lo - pose[0]) / dx)
        ty = np.where(dy > 0, (hi - pose[1]) / dy, (lo - pose[1]) / dy)
    return np.minimum(np.where(np.isfinite(tx), tx, np.inf), np.where(np.isfinite(ty), ty, np.inf))


def test_full_scan_of_a_square_room() -> None:
    res, lo, hi = 0.05, 1.0, 3.0
    grid = GridGeometry(0.0, 0.0, res, 80, 80)
    ogm = OccupancyGrid(grid, CFG)
    pose = np.array([1.73, 2.11, 0.3])
    angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    ogm.insert_scan(pose, room_ranges(pose, angles, lo, hi), angles, 3.5)
    b = ogm.belief()
    assert set(np.unique(b).tolist()) <= {UNKNOWN, FREE, OCCUPIED}
    x, y = grid.cell_centres()
    to_wall = np.minimum.reduce([x - lo, hi - x, y - lo, hi - y])  # >0 inside, <0 outside
    inside = to_wall > res  # more than one cell from any wall
    assert (b[inside] == FREE).all()
    occ = b == OCCUPIED
    assert occ.any()
    assert (np.abs(to_wall[occ]) <= res).all()  # every hit within one cell of a wall line
    assert not (b[to_wall < -res] != UNKNOWN).any()  # nothing beyond the walls
    # Every wall is hit along its whole length (rows/cols away from the corners).
    i_lo, i_hi = round(lo / res), round(hi / res)
    inner = slice(i_lo + 1, i_hi - 1)
    assert occ[inner, i_lo - 1:i_lo + 1].any(axis=1).all()  # wall x = lo
    assert occ[inner, i_hi - 1:i_hi + 1].any(axis=1).all()  # wall x = hi
    assert occ[i_lo - 1:i_lo + 1, inner].any(axis=0).all()  # wall y = lo
    assert occ[i_hi - 1:i_hi + 1, inner].any(axis=0).all()  # wall y = hi
    rows, cols = ogm.changed_window
    assert rows.start >= i_lo - 1 and cols.start >= i_lo - 1
    assert rows.stop <= i_hi + 1 and cols.stop <= i_hi + 1


def test_belief_is_cached_read_only_and_copy_is_a_snapshot() -> None:
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    view = ogm.belief()
    with pytest.raises(ValueError):
        view[0, 0] = FREE
    before = ogm.belief(copy=True)
    ogm.insert_scan(np.array([0.25, 0.55, 0.0]), np.array([1.0]), np.array([0.0]), 3.5)
    assert view[5, 12] == OCCUPIED  # the view follows the map
    assert before[5, 12] == UNKNOWN  # the copy does not
    ogm.reset()
    assert not ogm.known_mask().any() and not ogm.log_odds.any()
    assert ogm.scan_count == 0


def test_resolution_mismatch_and_bad_inputs_are_refused() -> None:
    with pytest.raises(ValueError, match="resolution"):
        OccupancyGrid(GridGeometry(0.0, 0.0, 0.1, 4, 4), MappingConfig(resolution_m=0.05))
    grid, cfg = grid_01()
    ogm = OccupancyGrid(grid, cfg)
    with pytest.raises(ValueError, match="beams"):
        ogm.insert_scan(np.zeros(3), np.ones(3), np.ones(2), 3.5)


def test_segment_cells_matches_an_exact_intersection_test() -> None:
    """The traversal visits exactly the cells whose interior the segment crosses."""
    rng = np.random.default_rng(7)
    grid = GridGeometry(0.0, 0.0, 1.0, 12, 12)
    for _ in range(200):
        p, q = rng.uniform(0.0, 12.0, size=(2, 2))
        cells = segment_cells(grid, p, q)
        steps = np.abs(np.diff(cells, axis=0)).sum(axis=1)
        assert (steps == 1).all()  # edge-connected walk
        assert cells[0].tolist() == [math.floor(p[1]), math.floor(p[0])]
        assert cells[-1].tolist() == [math.floor(q[1]), math.floor(q[0])]
        expected = set()
        for r in range(12):
            for c in range(12):
                if _segment_crosses_box(p, q, c, r, c + 1.0, r + 1.0):
                    expected.add((r, c))
        assert {tuple(rc) for rc in cells.tolist()} == expected


def _segment_crosses_box(p, q, x0, y0, x1, y1) -> bool:
    """Liang-Barsky: whether segment pq overlaps the open box with positive length."""
    t0, t1 = 0.0, 1.0
    d = q - p
    for lo, hi, pi, di in ((x0, x1, p[0], d[0]), (y0, y1, p[1], d[1])):
        if di == 0:
            if not lo < pi < hi:
                return False
            continue
        a, b = (lo - pi) / di, (hi - pi) / di
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    return t1 - t0 > 1e-12


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_property_single_beam_marks_exactly_the_traversed_cells(seed: int) -> None:
    rng = np.random.default_rng(seed)
    grid = GridGeometry(0.0, 0.0, 0.05, 30, 40)
    cfg = MappingConfig(hit_offset_m=float(rng.choice([0.0, rng.uniform(0.0, 0.05)])))
    ogm = OccupancyGrid(grid, cfg)
    pose = np.array([rng.uniform(-0.3, 2.3), rng.uniform(-0.3, 1.8), rng.uniform(-4, 4)])
    angle, max_range = rng.uniform(-math.pi, math.pi), 1.5
    r = rng.uniform(0.01, 2.0)
    ogm.insert_scan(pose, np.array([r]), np.array([angle]), max_range)
    hit = r < max_range
    reach = r + cfg.hit_offset_m if hit else max_range  # a return's end point moves on
    end = pose[:2] + reach * np.array([math.cos(pose[2] + angle), math.sin(pose[2] + angle)])
    cells = segment_cells(grid, pose[:2], end)
    expected = np.full(grid.shape, UNKNOWN, dtype=np.uint8)
    for k, (row, col) in enumerate(cells.tolist()):
        if 0 <= row < grid.height_cells and 0 <= col < grid.width_cells:
            last = k == len(cells) - 1
            expected[row, col] = OCCUPIED if (hit and last) else FREE
    np.testing.assert_array_equal(ogm.belief(), expected)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_beams=st.integers(0, 64))
def test_property_random_scans_keep_the_invariants(seed: int, n_beams: int) -> None:
    rng = np.random.default_rng(seed)
    grid = GridGeometry(0.0, 0.0, 0.05, 60, 50)
    ogm = OccupancyGrid(grid, CFG)
    for scan in range(3):
        pose = np.array([rng.uniform(-0.5, 3.0), rng.uniform(-0.5, 3.5), rng.uniform(-4, 4)])
        ranges = rng.uniform(-0.2, 2.5, size=n_beams)
        special = rng.random(n_beams)
        ranges[special < 0.1] = np.nan
        ranges[(special >= 0.1) & (special < 0.2)] = np.inf
        angles = rng.uniform(-math.pi, math.pi, size=n_beams)
        before = ogm.log_odds.copy()
        ogm.insert_scan(pose, ranges, angles, 2.0, min_range_m=0.05)
        lo = ogm.log_odds
        b = ogm.belief()
        assert b.dtype == np.uint8
        assert set(np.unique(b).tolist()) <= {UNKNOWN, FREE, OCCUPIED}
        np.testing.assert_array_equal(b, expected_belief(lo, CFG))
        assert lo.min() >= CFG.log_odds_min - 1e-6 and lo.max() <= CFG.log_odds_max + 1e-6
        changed = lo != before
        rows, cols = ogm.changed_window
        outside = changed.copy()
        outside[rows, cols] = False
        assert not outside.any()
        if scan == 0:  # from a blank map, each cell moved by one hit or one miss at most
            values = np.unique(lo)
            allowed = np.float32([0.0, CFG.log_odds_hit, CFG.log_odds_miss])
            assert np.isin(values, allowed).all()


# ---------------------------------------------------------------- semantic layer


def test_footprint_on_cell_boundaries_marks_exactly_the_covered_cells() -> None:
    grid = GridGeometry(0.0, 0.0, 0.05, 10, 10)
    layer = SemanticLayer(grid)
    assert layer.bits.dtype == np.uint8
    layer.add_footprint(0, np.array([[0.1, 0.1], [0.3, 0.1], [0.3, 0.2], [0.1, 0.2]]))
    expected = np.zeros(grid.shape, dtype=bool)
    expected[2:4, 2:6] = True
    np.testing.assert_array_equal(layer.class_mask(0), expected)
    # Clockwise winding, overlapping class 2: bits combine.
    layer.add_footprint(2, np.array([[0.2, 0.1], [0.2, 0.3], [0.4, 0.3], [0.4, 0.1]]))
    assert layer.bits[2, 4] == 0b101
    assert layer.bits[2, 2] == 0b001
    assert layer.bits[5, 7] == 0b100
    assert layer.bits[6, 7] == 0


def test_tiny_and_clipped_footprints() -> None:
    grid = GridGeometry(0.0, 0.0, 0.05, 10, 10)
    layer = SemanticLayer(grid)
    layer.add_footprint(1, np.array([[0.231, 0.121], [0.236, 0.121], [0.236, 0.127]]))
    assert np.argwhere(layer.class_mask(1)).tolist() == [[2, 4]]
    layer.add_footprint(3, np.array([[-1.0, -1.0], [0.1, -1.0], [0.1, 0.1], [-1.0, 0.1]]))
    assert np.argwhere(layer.class_mask(3)).tolist() == [[0, 0], [0, 1], [1, 0], [1, 1]]
    layer.add_footprint(4, np.array([[5.0, 5.0], [6.0, 5.0], [6.0, 6.0]]))  # wholly outside
    assert not layer.class_mask(4).any()
    layer.reset()
    assert not layer.bits.any()


def test_bit_width_grows_with_the_class_count_and_bad_classes_are_refused() -> None:
    grid = GridGeometry(0.0, 0.0, 0.05, 4, 4)
    assert SemanticLayer(grid, num_classes=8).bits.dtype == np.uint8
    layer = SemanticLayer(grid, num_classes=9)
    assert layer.bits.dtype == np.uint16
    layer.add_footprints([(8, np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]))])
    assert layer.bits[0, 0] == 1 << 8
    with pytest.raises(ValueError, match="class_index"):
        layer.add_footprint(9, np.zeros((3, 2)))
    with pytest.raises(ValueError):
        SemanticLayer(grid, num_classes=65)


def test_min_observations_needs_repeated_coverage() -> None:
    grid = GridGeometry(0.0, 0.0, 0.05, 10, 10)
    layer = SemanticLayer(grid, min_observations=2)
    square = np.array([[0.1, 0.1], [0.2, 0.1], [0.2, 0.2], [0.1, 0.2]])
    shifted = square + np.array([0.05, 0.0])
    layer.add_footprint(5, square)
    assert not layer.bits.any()  # one sighting is not enough
    layer.add_footprint(5, shifted)
    # Only the column both squares cover is confirmed.
    assert np.argwhere(layer.class_mask(5)).tolist() == [[2, 3], [3, 3]]
    layer.add_footprint(4, square)
    assert not layer.class_mask(4).any()  # counters are per class


@settings(max_examples=60, deadline=None)
@given(cx=st.floats(0.3, 1.7), cy=st.floats(0.3, 1.7), yaw=st.floats(-3.2, 3.2),
       length=st.floats(0.02, 0.9), width=st.floats(0.02, 0.6))
@example(cx=0.875, cy=0.3125, yaw=1.21875, length=0.875, width=0.0625)
def test_property_footprint_covers_inside_centres_and_stays_near(cx, cy, yaw, length, width):
    res = 0.05
    grid = GridGeometry(0.0, 0.0, res, 40, 40)
    layer = SemanticLayer(grid)
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array([length, width]) / 2
    poly = local @ np.array([[c, s], [-s, c]]) + np.array([cx, cy])
    layer.add_footprint(0, poly)
    mask = layer.class_mask(0)
    assert mask.any()
    x, y = grid.cell_centres()
    contour = poly.astype(np.float32).reshape(-1, 1, 2)
    signed = np.array([cv2.pointPolygonTest(contour, (float(px), float(py)), True)
                       for px, py in zip(x.ravel(), y.ravel(), strict=True)]).reshape(mask.shape)
    # Every centre inside by more than the rasteriser's rounding (half a cell, slanted) is covered.
    assert mask[signed > res * math.sqrt(0.5)].all()
    # Nothing farther than two cells. OpenCV's fill also marks the cells its edge lines pass
    # through; for a long, thin, slanted footprint (the example above, 6 cm wide) that reaches a
    # centre 1.49 cells outside, where 400 random footprints stayed within 1.16.
    assert (signed[mask] >= -2 * res).all()


# ---------------------------------------------------------------- SLAM interface


def test_pose_composition_round_trip() -> None:
    a = np.array([1.0, 2.0, 0.7])
    b = np.array([-0.5, 3.0, -2.9])
    np.testing.assert_allclose(compose_pose(a, relative_pose(a, b)), b, atol=1e-12)
    np.testing.assert_allclose(compose_pose(np.array([1.0, 0.0, math.pi / 2]),
                                            np.array([1.0, 0.0, 0.0])), [1.0, 1.0, math.pi / 2])


def test_oracle_uses_the_true_pose_and_records_the_trajectory() -> None:
    grid = GridGeometry(0.0, 0.0, 0.05, 40, 40)
    slam = OracleSlam(grid, CFG)
    slam.reset(np.array([0.5, 0.5, 0.0]))
    scan = LidarScan(np.array([0.5]), np.array([0.0]), 3.5)
    with pytest.raises(ValueError, match="true_pose"):
        slam.update(np.zeros(3), scan)
    true_pose = np.array([0.62, 0.5, 0.0])
    pose = slam.update(np.array([0.1, 0.0, 0.0]), scan, true_pose=true_pose)
    np.testing.assert_allclose(pose, true_pose)
    np.testing.assert_allclose(slam.trajectory, [[0.5, 0.5, 0.0], true_pose])
    reference = OccupancyGrid(grid, CFG)
    reference.insert_scan(true_pose, scan.ranges_m, scan.angles_rad, scan.max_range_m)
    np.testing.assert_array_equal(slam.belief(), reference.belief())
    assert slam.map_revision == 0
    slam.reset(np.array([1.0, 1.0, 7.0]))
    assert not slam.occupancy.known_mask().any()
    assert slam.trajectory.shape == (1, 3)
    assert -math.pi <= slam.pose[2] < math.pi


def test_oracle_pose_source_and_sensor_offset() -> None:
    grid = GridGeometry(0.0, 0.0, 0.05, 40, 40)
    truth = np.array([1.01, 0.51, math.pi / 2])
    slam = OracleSlam(grid, CFG, pose_source=lambda: truth)
    slam.reset(truth)
    # The sensor sits 0.1 m ahead of the robot: facing +y, it is at (1.01, 0.61).
    scan = LidarScan(np.array([0.5]), np.array([0.0]), 3.5,
                     sensor_offset_xyyaw=np.array([0.1, 0.0, 0.0]))
    slam.update(np.zeros(3), scan)
    rows, cols = np.nonzero(slam.belief() == OCCUPIED)
    assert (rows.tolist(), cols.tolist()) == ([22], [20])  # y = 1.11 m, x = 1.01 m
    assert slam.belief()[12:22, 20].tolist() == [FREE] * 10


def test_dead_reckoning_composes_odometry() -> None:
    slam = DeadReckoningSlam(GridGeometry(0.0, 0.0, 0.05, 10, 10), CFG)
    slam.reset(np.zeros(3))
    slam.update(np.array([1.0, 0.0, math.pi / 2]), None, true_pose=np.array([9.0, 9.0, 0.0]))
    pose = slam.update(np.array([1.0, 0.0, math.pi / 2]))
    np.testing.assert_allclose(pose, [1.0, 1.0, -math.pi], atol=1e-12)
    assert slam.trajectory.shape == (3, 3)


def test_lidar_scan_checks_shapes() -> None:
    with pytest.raises(ValueError, match="shape"):
        LidarScan(np.ones(3), np.ones(2), 3.5)
    with pytest.raises(ValueError, match="max_range"):
        LidarScan(np.ones(2), np.ones(2), 0.0)
