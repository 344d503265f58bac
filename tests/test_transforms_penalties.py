"""Travel and collision penalties, the frontier-count reward and the shared reward-term base."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import StubEnv
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import Compose, RewardSum, TransformedEnv
from torchrl.envs.utils import check_env_specs

from rasls.mapping.cells import FREE, OCCUPIED, UNKNOWN
from rasls.transforms.penalties import (
    CollisionPenalty,
    FinishBonus,
    FrontierCountReward,
    TimePenalty,
    TravelPenalty,
    removed_frontier_count,
)
from rasls.transforms.reward_term import RewardTermTransform, add_scalar_spec, reward_term_key

# Three 4 x 6 beliefs: the known free area grows to the right, its frontier column moves along.
U, F, X = UNKNOWN, FREE, OCCUPIED  # X: occupied
BELIEFS = [
    np.array([[F, F, U, U, U, U]] * 4, np.uint8),  # frontier: column 1 (4 cells)
    np.array([[F, F, F, F, U, U]] * 4, np.uint8),  # frontier: column 3; column 1 removed: 4
    np.array([[F, F, F, F, F, X]] * 4, np.uint8),  # no frontier left; column 3 removed: 4
]
TRAVEL = [0.0, 1.5, 4.0]          # cumulative metres after the reset and each step
FAILED = [False, True, False]     # step 1 fails its navigation
COVERAGE = [0.3, 0.7, 0.96]       # the last step completes the exploration (success at 0.95)
SUCCESS_COVERAGE = 0.95
ENV_REWARD = 1.0


class ScriptedEnv(StubEnv):
    """A fake occupancy-grid environment replaying fixed frames: belief, cumulative travel and
    the navigation-failure flag, with a constant reward; the episode ends after the last frame."""

    def __init__(self) -> None:
        super().__init__(Composite(
            belief=Bounded(0, OCCUPIED, shape=BELIEFS[0].shape, dtype=torch.uint8),
            episode_travel_m=Unbounded(shape=(1,), dtype=torch.float32),
            nav_failed=Categorical(2, shape=(1,), dtype=torch.bool),
            collision=Categorical(2, shape=(1,), dtype=torch.bool),
            coverage=Bounded(0.0, 1.0, shape=(1,), dtype=torch.float32),
        ), full_done=True)

    def _frame(self, done: bool) -> TensorDict:
        i = self._i
        return TensorDict({
            "belief": torch.from_numpy(BELIEFS[i].copy()),
            "episode_travel_m": torch.tensor([TRAVEL[i]]),
            "nav_failed": torch.tensor([FAILED[i]]),
            "collision": torch.tensor([False]),
            "coverage": torch.tensor([COVERAGE[i]]),
            "done": torch.tensor([done]), "terminated": torch.tensor([done]),
            "truncated": torch.tensor([False]),
        }, batch_size=[])

    def _reset(self, tensordict=None, **kwargs) -> TensorDict:
        self._i = 0
        return self._frame(False)

    def _step(self, tensordict: TensorDict) -> TensorDict:
        self._i += 1
        frame = self._frame(self._i == len(BELIEFS) - 1)
        frame["reward"] = torch.tensor([ENV_REWARD])
        return frame


def _pair(i: int, reward: float | None = ENV_REWARD) -> tuple[TensorDict, TensorDict]:
    """The tensordicts at step ``i`` (``t``) and ``i + 1`` (``t+1``) of the script."""
    def td(j: int) -> TensorDict:
        return TensorDict({"belief": torch.from_numpy(BELIEFS[j].copy()),
                           "episode_travel_m": torch.tensor([TRAVEL[j]]),
                           "nav_failed": torch.tensor([FAILED[j]]),
                           "collision": torch.tensor([False]),
                           "coverage": torch.tensor([COVERAGE[j]])}, batch_size=[])
    t, t1 = td(i), td(i + 1)
    if reward is not None:
        t1["reward"] = torch.tensor([reward])
    return t, t1


# ---------------------------------------------------------------------------- alone
def test_travel_penalty_is_minus_the_cumulative_distance() -> None:
    transform = TravelPenalty(scale=0.5)
    for i, expected in [(0, -0.75), (1, -2.0)]:  # -0.5 x 1.5 m, then -0.5 x 4.0 m (it grows)
        out = transform._step(*_pair(i))
        assert out["reward_terms", "travel"].item() == pytest.approx(expected)
        assert out["reward"].item() == pytest.approx(ENV_REWARD + expected)


def test_travel_penalty_reads_a_configurable_key() -> None:
    t, t1 = _pair(0)
    t1["travel_m"] = torch.tensor([0.25])
    out = TravelPenalty(in_key="travel_m")._step(t, t1)
    assert out["reward_terms", "travel"].item() == pytest.approx(-0.25)


def test_time_penalty_prices_the_steps_seconds_not_the_episodes() -> None:
    t, t1 = _pair(1)
    t1["elapsed_s"] = torch.tensor([8.0])  # this step's drive; the episode's path is 4 m long
    out = TimePenalty(scale=0.25)._step(t, t1)
    assert out["reward_terms", "time"].item() == pytest.approx(-2.0)
    assert out["reward"].item() == pytest.approx(ENV_REWARD - 2.0)
    with pytest.raises(ValueError, match="TimePenalty: 'scale' must be finite"):
        TimePenalty(scale=float("inf"))


def test_collision_penalty_on_failed_steps_only() -> None:
    failed = CollisionPenalty()._step(*_pair(0))
    assert failed["reward_terms", "collision"].item() == -20.0
    assert failed["reward"].item() == ENV_REWARD - 20.0
    reached = CollisionPenalty()._step(*_pair(1))
    assert reached["reward_terms", "collision"].item() == 0.0
    assert reached["reward"].item() == ENV_REWARD


def test_collision_penalty_with_another_flag_and_value() -> None:
    t, t1 = _pair(0)
    out = CollisionPenalty(penalty=-5.0, in_key="collision")._step(t, t1)
    assert out["reward_terms", "collision"].item() == 0.0  # navigation failed, no collision
    t1["collision"] = torch.tensor([True])
    assert CollisionPenalty(-5.0, "collision")._step(t, t1)["reward_terms", "collision"] == -5.0


def test_finish_bonus_on_the_step_that_reaches_the_success_coverage_only() -> None:
    finish = FinishBonus(bonus=10.0, success_coverage=SUCCESS_COVERAGE)
    assert finish._step(*_pair(0))["reward_terms", "finish"].item() == 0.0   # 0.3 -> 0.7
    out = finish._step(*_pair(1))                                            # 0.7 -> 0.96
    assert out["reward_terms", "finish"].item() == 10.0
    assert out["reward"].item() == ENV_REWARD + 10.0
    t, t1 = _pair(1)
    t1["coverage"] = torch.tensor([SUCCESS_COVERAGE])  # exactly the criterion is a success
    assert finish._step(t, t1)["reward_terms", "finish"].item() == 10.0
    t1["coverage"] = torch.tensor([0.9499])
    assert finish._step(t, t1)["reward_terms", "finish"].item() == 0.0


@pytest.mark.parametrize("coverage", [0.0, 1.2, float("nan")])
def test_finish_bonus_refuses_a_success_coverage_outside_0_1(coverage: float) -> None:
    with pytest.raises(ValueError, match="FinishBonus: 'success_coverage'"):
        FinishBonus(10.0, coverage)


def test_removed_frontier_count_by_hand() -> None:
    assert removed_frontier_count(BELIEFS[0], BELIEFS[1]) == 4
    assert removed_frontier_count(BELIEFS[1], BELIEFS[2]) == 4
    assert removed_frontier_count(BELIEFS[0], BELIEFS[0]) == 0
    # A frontier cell that turns occupied is removed too; new frontier cells do not count.
    before = np.array([[F, U, U]], np.uint8)
    after = np.array([[X, F, U]], np.uint8)
    assert removed_frontier_count(before, after) == 1
    with pytest.raises(ValueError, match="same shape"):
        removed_frontier_count(BELIEFS[0], BELIEFS[0][:, :3])


def test_frontier_count_reward_alone() -> None:
    out = FrontierCountReward(scale=0.25)._step(*_pair(0))
    assert out["reward_terms", "frontier"].item() == pytest.approx(1.0)
    assert out["reward"].item() == pytest.approx(ENV_REWARD + 1.0)


def test_frontier_count_reward_batched() -> None:
    before = torch.from_numpy(np.stack([BELIEFS[0], BELIEFS[1]]))
    after = torch.from_numpy(np.stack([BELIEFS[0], BELIEFS[2]]))
    out = FrontierCountReward()._step(TensorDict({"belief": before}, [2]),
                                      TensorDict({"belief": after}, [2]))
    assert out["reward_terms", "frontier"].tolist() == [[0.0], [4.0]]


def test_term_creates_the_reward_when_missing() -> None:
    out = TravelPenalty()._step(*_pair(0, reward=None))
    assert out["reward"].item() == pytest.approx(-1.5)


def test_missing_input_key_is_named() -> None:
    t, t1 = _pair(0)
    del t1["nav_failed"]
    with pytest.raises(KeyError, match=r"'nav_failed'.*t\+1"):
        CollisionPenalty()._step(t, t1)


@pytest.mark.parametrize("make", [lambda: TravelPenalty(scale=float("nan")),
                                  lambda: CollisionPenalty(penalty=float("inf")),
                                  lambda: FrontierCountReward(scale=float("-inf")),
                                  lambda: FinishBonus(float("inf"), SUCCESS_COVERAGE)])
def test_non_finite_parameters_are_refused(make) -> None:
    with pytest.raises(ValueError, match="must be finite"):
        make()


def test_reset_writes_zero_terms() -> None:
    for transform in (TravelPenalty(), CollisionPenalty(), FrontierCountReward(),
                      FinishBonus(10.0, SUCCESS_COVERAGE)):
        out = transform._reset(TensorDict({}, []), TensorDict({}, [3]))
        assert out[transform.term_key].shape == (3, 1)
        assert not out[transform.term_key].any()


# ---------------------------------------------------------------------------- in an environment
@pytest.mark.parametrize(("transform", "key", "expected"), [
    (TravelPenalty(scale=0.5), "travel", [-0.75, -2.0]),
    (CollisionPenalty(), "collision", [-20.0, 0.0]),
    (FrontierCountReward(scale=0.25), "frontier", [1.0, 1.0]),
    (FinishBonus(10.0, SUCCESS_COVERAGE), "finish", [0.0, 10.0]),
])
def test_in_a_transformed_env(transform: RewardTermTransform, key: str,
                              expected: list[float]) -> None:
    env = TransformedEnv(ScriptedEnv(), transform)
    check_env_specs(env)
    rollout = env.rollout(5)
    assert rollout.shape == (2,)
    assert rollout["reward_terms", key][0].item() == 0.0  # written by the reset
    assert rollout["next", "reward_terms", key].squeeze(-1).tolist() == pytest.approx(expected)
    assert rollout["next", "reward"].squeeze(-1).tolist() == pytest.approx(
        [ENV_REWARD + e for e in expected])


def test_composed_terms_all_add_into_the_reward() -> None:
    env = TransformedEnv(ScriptedEnv(), Compose(
        TravelPenalty(scale=0.5), CollisionPenalty(), FrontierCountReward(scale=0.25),
        RewardSum()))
    check_env_specs(env)
    rollout = env.rollout(5)
    terms = rollout["next", "reward_terms"]
    assert set(terms.keys()) == {"travel", "collision", "frontier"}
    assert terms["travel"].squeeze(-1).tolist() == pytest.approx([-0.75, -2.0])
    assert terms["collision"].squeeze(-1).tolist() == [-20.0, 0.0]
    assert terms["frontier"].squeeze(-1).tolist() == [1.0, 1.0]
    # 1 - 0.75 - 20 + 1 = -18.75, then 1 - 2 + 0 + 1 = 0
    assert rollout["next", "reward"].squeeze(-1).tolist() == pytest.approx([-18.75, 0.0])
    assert rollout["next", "episode_reward"][-1].item() == pytest.approx(-18.75)
    assert env.reward_keys == ["reward"]  # the terms are observations, not extra rewards


def test_forward_on_a_stored_transition() -> None:
    t, t1 = _pair(0, reward=0.0)
    t["next"] = t1
    out = Compose(TravelPenalty(), CollisionPenalty())(t)
    assert out["next", "reward"].item() == pytest.approx(-1.5 - 20.0)


# ---------------------------------------------------------------------------- the base helpers
def test_reward_term_key_and_scalar_spec() -> None:
    assert reward_term_key("travel") == ("reward_terms", "travel")
    with pytest.raises(ValueError, match="'name'"):
        reward_term_key("")
    spec = Composite(reward_terms=Composite(map=Unbounded(shape=(2, 1)), shape=(2,)), shape=(2,))
    add_scalar_spec(spec, ("reward_terms", "travel"))
    add_scalar_spec(spec, "flat")
    assert set(spec["reward_terms"].keys()) == {"map", "travel"}  # the existing entry stays
    assert spec["reward_terms", "travel"].shape == (2, 1)
    assert spec["flat"].dtype == torch.float32


def test_forward_refuses_a_transition_that_already_holds_the_term():
    from tensordict import TensorDict

    from rasls.transforms import CollisionPenalty

    td = TensorDict({"next": {"nav_failed": torch.tensor([True]), "reward": torch.zeros(1)}}, [])
    once = CollisionPenalty(-20.0).forward(td)
    assert once["next", "reward"].item() == -20.0
    with pytest.raises(RuntimeError, match="count it twice"):
        CollisionPenalty(-20.0).forward(once)
