"""The differential-map reward r_p: eq. (4) on hand-built maps, both halves of the paper's Fig. 3
(a pose jitter gains nothing, a genuinely new room counts in full), and the TorchRL transform."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import GrowingMapEnv
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from tensordict import TensorDict
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import check_env_specs

from rasls.mapping.cells import FREE, OCCUPIED, UNKNOWN
from rasls.transforms.diffmap import (
    DifferentialMapReward,
    filter_new_area,
    new_free_mask,
    region_inconsistency,
)
from rasls.transforms.penalties import TravelPenalty

# ---------------------------------------------------------------------------- a realistic belief
H, W = 100, 140
SIDE_ROOM_INTERIOR = (24, 48, 90, 122)  # rows, columns (half-open): 24 x 32 cells
SOFA = (32, 38, 100, 110)               # 6 x 10 cells inside the side room
DOOR = (30, 40, 88, 90)                 # 10 rows, through both one-cell walls (columns 88, 89)


def office(dr: int = 0, dc: int = 0, side_room_seen: bool = False) -> np.ndarray:
    """A partly explored office, drawn ``(dr, dc)`` cells off (a SLAM pose correction).

    Main room: one-cell walls (the lidar marks surfaces), interior rows 12..55 seen, the rest of
    the room not yet (a frontier across it); a desk with an unseen shadow behind it; a doorway in
    the right wall onto a side room that is unknown until ``side_room_seen``.
    """
    belief = np.full((H, W), UNKNOWN, np.uint8)

    def box(r0: int, r1: int, c0: int, c1: int, value: int) -> None:
        belief[r0 + dr:r1 + dr, c0 + dc:c1 + dc] = value

    box(11, 56, 11, 89, OCCUPIED)          # top, left and right walls of the seen part
    box(12, 56, 12, 88, FREE)              # seen interior
    box(25, 33, 30, 42, OCCUPIED)          # a desk
    box(33, 46, 32, 40, UNKNOWN)           # its lidar shadow
    box(DOOR[0], DOOR[1], DOOR[2], DOOR[2] + 1, FREE)  # doorway in the main room's wall
    if side_room_seen:
        box(23, 49, 89, 123, OCCUPIED)     # side room walls
        box(*SIDE_ROOM_INTERIOR, FREE)
        box(DOOR[0], DOOR[1], DOOR[2] + 1, DOOR[3], FREE)  # doorway in the side room's wall
        box(*SOFA, OCCUPIED)
    return belief


def area(box: tuple[int, int, int, int]) -> int:
    return (box[1] - box[0]) * (box[3] - box[2])


@pytest.mark.parametrize("shift", [(1, 1), (2, 2), (0, 2), (2, -1), (-1, 1)])
def test_fig3a_pose_jitter_gains_nothing(shift: tuple[int, int]) -> None:
    before, after = office(), office(*shift)
    changed = int(np.count_nonzero(before != after))
    raw = int(np.count_nonzero(new_free_mask(before, after)))
    assert changed > 100 and raw > 25  # a raw count would reward the jitter
    kept = int(np.count_nonzero(filter_new_area(before, after)))
    assert kept <= 0.02 * raw


def test_fig3a_large_jitter_raw_count_is_large() -> None:
    before, after = office(), office(2, 2)
    raw = int(np.count_nonzero(new_free_mask(before, after)))
    assert raw > 200
    assert np.count_nonzero(filter_new_area(before, after)) == 0


def test_contour_score_alone_drops_slivers_between_a_moved_wall_and_unknown_space() -> None:
    # Shifted two cells right, the one-cell walls leave unknown-to-free slivers beside
    # occupied-to-free cells: the contour score drops them even without the opening.
    before, after = office(), office(0, 2)
    raw = int(np.count_nonzero(new_free_mask(before, after)))
    kept = int(np.count_nonzero(filter_new_area(before, after, open_kernel=0)))
    assert kept <= 0.5 * raw
    assert np.count_nonzero(filter_new_area(before, after, threshold=1.0, open_kernel=0)) == raw


def test_fig3b_a_genuine_new_room_counts_in_full() -> None:
    before, after = office(), office(side_room_seen=True)
    # By hand: the side room's interior, less the sofa (seen occupied), plus the 10 doorway
    # cells of the side room's wall; all of it is at least 3 cells wide, so the opening keeps it.
    expected = area(SIDE_ROOM_INTERIOR) - area(SOFA) + (DOOR[1] - DOOR[0])
    assert expected == 24 * 32 - 6 * 10 + 10
    mask = filter_new_area(before, after)
    assert int(mask.sum()) == expected
    assert not mask[SOFA[0]:SOFA[1], SOFA[2]:SOFA[3]].any()


@pytest.mark.parametrize("shift", [(1, 1), (2, 2)])
def test_fig3b_new_room_survives_a_simultaneous_jitter(shift: tuple[int, int]) -> None:
    expected = area(SIDE_ROOM_INTERIOR) - area(SOFA) + (DOOR[1] - DOOR[0])
    kept = int(filter_new_area(office(), office(*shift, side_room_seen=True)).sum())
    assert abs(kept - expected) <= 0.05 * expected


# ---------------------------------------------------------------------------- worked examples
def _block_with_free_to_occupied(cells: list[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
    """7 x 7, all unknown; a new 3 x 3 free block at rows/cols 2..4; ``cells`` go free -> occupied.

    The block's contour is its 8 ring cells (the centre is inside). A free-to-occupied cell in
    the row above the block is a neighbour of as many ring cells as it touches.
    """
    before = np.zeros((7, 7), np.uint8)
    after = before.copy()
    after[2:5, 2:5] = FREE
    for r, c in cells:
        before[r, c], after[r, c] = FREE, OCCUPIED
    return before, after


TOP_ROW = [(1, c) for c in range(1, 6)]  # touches the top ring cells 2 + 3 + 3 + ... = 9 times


def test_eq4_just_below_the_threshold_is_kept() -> None:
    # 9 (top row) + 2 ((2, 1) neighbours ring cells (2, 2) and (3, 2)) = 11 inconsistent
    # neighbours over 8 contour pixels: 11 / 64 = 0.171875 <= 0.18.
    before, after = _block_with_free_to_occupied([*TOP_ROW, (2, 1)])
    labels, inconsistency = region_inconsistency(before, after)
    assert inconsistency[labels[3, 3]] == pytest.approx(11 / 64)
    assert filter_new_area(before, after, open_kernel=0).sum() == 9


def test_eq4_just_above_the_threshold_is_dropped() -> None:
    # 9 + 3 ((3, 1) neighbours (2, 2), (3, 2), (4, 2)) = 12: 12 / 64 = 0.1875 > 0.18.
    before, after = _block_with_free_to_occupied([*TOP_ROW, (3, 1)])
    labels, inconsistency = region_inconsistency(before, after)
    assert inconsistency[labels[3, 3]] == pytest.approx(12 / 64)
    assert filter_new_area(before, after, open_kernel=0).sum() == 0
    # Kept at a threshold equal to its inconsistency: only a larger share drops a region.
    assert filter_new_area(before, after, threshold=12 / 64, open_kernel=0).sum() == 9


def test_eq4_counts_8_neighbours_of_the_outer_contour_only() -> None:
    # A 5 x 5 new block with a free-to-occupied cell in its middle: the cell is inside the
    # region's hole, not a neighbour of the outer contour, so the region is fully consistent.
    before = np.zeros((7, 7), np.uint8)
    after = before.copy()
    after[1:6, 1:6] = FREE
    before[3, 3], after[3, 3] = FREE, OCCUPIED
    labels, inconsistency = region_inconsistency(before, after)
    assert inconsistency[labels[1, 1]] == 0.0


def test_consistent_changes_are_unchanged_unknown_to_free_and_unknown_to_occupied() -> None:
    before = np.zeros((3, 3), np.uint8)
    after = np.array([[2, 0, 2], [1, 1, 0], [2, 2, 2]], np.uint8)  # U->O, U->U around a U->F
    labels, inconsistency = region_inconsistency(before, after)
    assert inconsistency[labels[1, 1]] == 0.0
    # Each inconsistent kind (F->O, O->F, F->U, O->U) counts once as a neighbour of (1, 1).
    for b, a in [(FREE, OCCUPIED), (OCCUPIED, FREE), (FREE, UNKNOWN), (OCCUPIED, UNKNOWN)]:
        before_k, after_k = np.zeros((3, 3), np.uint8), np.zeros((3, 3), np.uint8)
        after_k[1, 1] = FREE
        before_k[0, 0], after_k[0, 0] = b, a
        labels, inconsistency = region_inconsistency(before_k, after_k)
        assert inconsistency[labels[1, 1]] == pytest.approx(1 / 8)


def test_map_edge_counts_as_consistent() -> None:
    before = np.zeros((2, 2), np.uint8)
    after = np.full((2, 2), FREE, np.uint8)
    _, inconsistency = region_inconsistency(before, after)
    assert inconsistency[1] == 0.0
    assert filter_new_area(before, after, threshold=0.0, open_kernel=0).all()


def test_threshold_one_keeps_every_region() -> None:
    before, after = _block_with_free_to_occupied([(r, c) for r in (1, 5) for c in range(1, 6)]
                                                 + [(r, c) for r in (2, 3, 4) for c in (1, 5)])
    assert filter_new_area(before, after, open_kernel=0).sum() == 0
    assert filter_new_area(before, after, threshold=1.0, open_kernel=0).sum() == 9


def test_region_inside_another_regions_hole_is_scored() -> None:
    before = np.zeros((9, 9), np.uint8)
    after = before.copy()
    after[1:8, 1:8] = FREE
    after[2:7, 2:7] = OCCUPIED  # a ring of new free cells ...
    after[4, 4] = FREE          # ... around a one-cell new region
    labels, inconsistency = region_inconsistency(before, after)
    assert labels.max() == 2
    assert np.all(np.isfinite(inconsistency[1:]))


def test_opening_removes_a_one_cell_wide_sliver_and_keeps_a_wide_one() -> None:
    before = np.zeros((9, 12), np.uint8)
    after = before.copy()
    after[1, 1:11] = FREE     # a consistent sliver, one cell wide
    after[4:7, 1:11] = FREE   # a consistent band, three cells wide
    for k in (0, 1):
        assert filter_new_area(before, after, open_kernel=k).sum() == 10 + 30
    mask = filter_new_area(before, after, open_kernel=3)
    assert mask.sum() == 30 and not mask[1].any()
    assert filter_new_area(before, after, open_kernel=5).sum() == 0


# ---------------------------------------------------------------------------- properties
belief_maps = arrays(np.uint8, (12, 14), elements=st.integers(UNKNOWN, OCCUPIED))


@settings(max_examples=60, deadline=None)
@given(before=belief_maps, after=belief_maps, threshold=st.floats(0.0, 1.0),
       open_kernel=st.sampled_from([0, 1, 3, 5]))
def test_mask_is_a_subset_of_unknown_to_free(before, after, threshold, open_kernel) -> None:
    mask = filter_new_area(before, after, threshold, open_kernel)
    assert mask.dtype == bool and mask.shape == before.shape
    assert not (mask & ~new_free_mask(before, after)).any()


@settings(max_examples=40, deadline=None)
@given(before=belief_maps, after=belief_maps, t1=st.floats(0.0, 1.0), t2=st.floats(0.0, 1.0))
def test_a_higher_threshold_keeps_a_superset(before, after, t1, t2) -> None:
    low, high = sorted((t1, t2))
    assert not (filter_new_area(before, after, low) & ~filter_new_area(before, after, high)).any()


@settings(max_examples=40, deadline=None)
@given(before=belief_maps, after=belief_maps)
def test_every_region_gets_a_score_in_unit_interval(before, after) -> None:
    labels, inconsistency = region_inconsistency(before, after)
    assert inconsistency.shape == (labels.max() + 1,)
    assert np.all((inconsistency[1:] >= 0) & (inconsistency[1:] <= 1))


@settings(max_examples=30, deadline=None)
@given(belief=belief_maps)
def test_identical_maps_give_an_empty_mask(belief) -> None:
    assert not filter_new_area(belief, belief.copy()).any()


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(("before", "after", "kwargs", "error", "match"), [
    (np.zeros((4, 4), np.int64), np.zeros((4, 4), np.uint8), {}, TypeError, "'before'"),
    (np.zeros((4, 4), np.uint8), np.zeros((4, 4), float), {}, TypeError, "'after'"),
    (np.zeros((4, 4), np.uint8), np.zeros((4, 5), np.uint8), {}, ValueError, "shapes differ"),
    (np.zeros((4,), np.uint8), np.zeros((4,), np.uint8), {}, ValueError, "'before'.*2-D"),
    (np.full((4, 4), 3, np.uint8), np.zeros((4, 4), np.uint8), {}, ValueError, "'before' holds"),
    (np.zeros((4, 4), np.uint8), np.full((4, 4), 255, np.uint8), {}, ValueError, "'after' holds"),
    (np.zeros((4, 4), np.uint8), np.zeros((4, 4), np.uint8), {"threshold": 1.5}, ValueError,
     "'threshold'"),
    (np.zeros((4, 4), np.uint8), np.zeros((4, 4), np.uint8), {"threshold": float("nan")},
     ValueError, "'threshold'"),
    (np.zeros((4, 4), np.uint8), np.zeros((4, 4), np.uint8), {"open_kernel": -1}, ValueError,
     "'open_kernel'"),
    (np.zeros((4, 4), np.uint8), np.zeros((4, 4), np.uint8), {"open_kernel": 4}, ValueError,
     "'open_kernel' must be odd"),
    (np.zeros((4, 4), np.uint8), np.zeros((4, 4), np.uint8), {"open_kernel": 2.0}, TypeError,
     "'open_kernel'"),
])
def test_bad_input_is_refused_naming_the_argument(before, after, kwargs, error, match) -> None:
    with pytest.raises(error, match=match):
        filter_new_area(before, after, **kwargs)


def test_transform_refuses_bad_parameters() -> None:
    with pytest.raises(ValueError, match="'resolution_m'"):
        DifferentialMapReward(resolution_m=0.0)
    with pytest.raises(ValueError, match="'threshold'"):
        DifferentialMapReward(resolution_m=0.05, threshold=-0.1)
    with pytest.raises(ValueError, match="'scale'"):
        DifferentialMapReward(resolution_m=0.05, scale=float("inf"))


# ---------------------------------------------------------------------------- the transform
RES = 0.05


def _td(belief: np.ndarray, **entries: torch.Tensor) -> TensorDict:
    return TensorDict({"belief": torch.from_numpy(belief), **entries}, batch_size=[])


def test_transform_on_hand_built_tensordicts_adds_into_reward() -> None:
    t = _td(office())
    t1 = _td(office(side_room_seen=True), reward=torch.tensor([1.5]))
    transform = DifferentialMapReward(resolution_m=RES, scale=2.0,
                                      raw_key=("diffmap", "raw_cells"))
    out = transform._step(t, t1)
    cells = 24 * 32 - 6 * 10 + 10
    term = out["reward_terms", "map"]
    assert term.dtype == torch.float32 and term.shape == (1,)
    assert term.item() == pytest.approx(cells * RES ** 2 * 2.0)
    assert out["reward"].item() == pytest.approx(1.5 + cells * RES ** 2 * 2.0)
    assert out["diffmap", "raw_cells"].item() == cells


def test_transform_on_a_jitter_adds_nothing_and_creates_the_reward_when_missing() -> None:
    out = DifferentialMapReward(resolution_m=RES)._step(_td(office()), _td(office(2, 2)))
    assert out["reward_terms", "map"].item() == 0.0
    assert out["reward"].item() == 0.0


def test_transform_handles_batch_dimensions() -> None:
    before = torch.from_numpy(np.stack([office(), office()]))
    after = torch.from_numpy(np.stack([office(1, 1), office(side_room_seen=True)]))
    t = TensorDict({"belief": before}, batch_size=[2])
    t1 = TensorDict({"belief": after, "reward": torch.zeros(2, 1)}, batch_size=[2])
    out = DifferentialMapReward(resolution_m=1.0)._step(t, t1)
    assert out["reward_terms", "map"].squeeze(-1).tolist() == [0.0, 718.0]


def test_transform_forward_on_a_stored_transition() -> None:
    td = _td(office())
    td["next"] = _td(office(side_room_seen=True), reward=torch.zeros(1))
    out = DifferentialMapReward(resolution_m=1.0)(td)
    assert out["next", "reward_terms", "map"].item() == 718.0


def test_transform_names_a_missing_belief() -> None:
    with pytest.raises(KeyError, match=r"'belief'.*at t"):
        DifferentialMapReward(resolution_m=RES)._step(TensorDict({}, []), _td(office()))


def test_transformed_env_passes_check_env_specs_and_adds_into_the_env_reward() -> None:
    env = TransformedEnv(GrowingMapEnv(), DifferentialMapReward(resolution_m=0.5, open_kernel=1))
    check_env_specs(env)
    rollout = env.rollout(3)
    # Reset writes a zero term; each step adds 4 rows x 11 free cells x 0.25 m^2 = 11 m^2.
    assert rollout["reward_terms", "map"][0].item() == 0.0
    terms = rollout["next", "reward_terms", "map"].squeeze(-1).tolist()
    assert terms == [11.0, 11.0, 11.0]
    assert rollout["next", "reward"].squeeze(-1).tolist() == [21.0, 21.0, 21.0]


def test_composed_with_a_penalty_and_an_extra_key() -> None:
    env = TransformedEnv(GrowingMapEnv(), Compose(
        DifferentialMapReward(resolution_m=0.5, open_kernel=1, raw_key=("diffmap", "raw_cells")),
        TravelPenalty(scale=2.0)))
    check_env_specs(env)
    rollout = env.rollout(3)
    nxt = rollout["next"]
    assert nxt["diffmap", "raw_cells"].squeeze(-1).tolist() == [44.0, 44.0, 44.0]
    assert nxt["reward_terms", "travel"].squeeze(-1).tolist() == [-2.0, -4.0, -6.0]
    assert nxt["reward"].squeeze(-1).tolist() == [19.0, 17.0, 15.0]
