"""The evaluation's 95 % intervals: worked examples, invariants, and the summary's use of them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rasls.evaluation.episodes import EpisodeRecord
from rasls.evaluation.intervals import (
    cluster_bootstrap_interval,
    success_interval,
    wilson_interval,
)
from rasls.evaluation.summary import summarise, table_markdown


def test_wilson_interval_by_hand():
    # 5 of 10: centre (0.5 + z^2/20) / (1 + z^2/10) = 0.5; half-width
    # z sqrt(0.025 + z^2/400) / (1 + z^2/10) = 1.95996 * 0.18602 / 1.38415 = 0.26341.
    assert wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    # 8 of 8: centre (1 + z^2/16) / (1 + z^2/8) = 0.83780, half-width 0.16220.
    assert wilson_interval(8, 8) == pytest.approx((0.67560, 1.0), abs=1e-5)
    assert wilson_interval(0, 4)[0] == 0.0


@pytest.mark.parametrize("successes, trials", [(3, 0), (-1, 4), (5, 4)])
def test_wilson_interval_refuses_impossible_counts(successes, trials):
    with pytest.raises(ValueError, match="successes <= trials"):
        wilson_interval(successes, trials)


def test_a_constant_sample_has_a_point_interval():
    groups = [np.full(4, 2.5), np.full(3, 2.5)]
    assert cluster_bootstrap_interval(groups, resamples=500) == (2.5, 2.5)


def test_the_seed_level_widens_the_interval():
    # Two seeds whose episodes agree within a seed but not across: pooling the episodes as one
    # group hides the seed-to-seed spread that the two-level bootstrap keeps.
    seeds = [np.zeros(20), np.ones(20)]
    pooled = cluster_bootstrap_interval([np.concatenate(seeds)], resamples=4000)
    clustered = cluster_bootstrap_interval(seeds, resamples=4000)
    assert clustered[1] - clustered[0] > 2 * (pooled[1] - pooled[0])
    assert clustered == (0.0, 1.0)


def test_the_success_interval_is_never_narrower_than_wilson():
    low, high = success_interval([[True] * 8])
    assert (low, high) == pytest.approx(wilson_interval(8, 8))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.floats(0, 100), min_size=1, max_size=8), min_size=1, max_size=4))
def test_the_interval_lies_within_the_data(groups):
    arrays = [np.array(g) for g in groups]
    low, high = cluster_bootstrap_interval(arrays, resamples=400)
    everything = np.concatenate(arrays)
    assert everything.min() - 1e-9 <= low <= high <= everything.max() + 1e-9


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 40), st.data())
def test_the_success_interval_holds_the_observed_rate(trials, data):
    successes = data.draw(st.integers(0, trials))
    outcomes = [True] * successes + [False] * (trials - successes)
    low, high = success_interval([outcomes])
    assert 0.0 <= low <= successes / trials <= high <= 1.0


def _record(policy: str, success: bool, time_s: float) -> EpisodeRecord:
    return EpisodeRecord(method="rasls", policy=policy, scene="s", episode=0, seed=0,
                         success=success, crashed=False, final_coverage=0.96 if success else 0.8,
                         decision_steps=2, exploration_time_s=time_s, path_length_m=10.0,
                         collisions=0, planning_ms_per_decision=1.0,
                         coverage_per_step=[0.1, 0.5, 0.96 if success else 0.8])


def test_the_summary_pools_seeds_and_keeps_each_one():
    records = [_record("seed0", True, 100.0), _record("seed0", True, 120.0),
               _record("seed1", False, 300.0), _record("seed1", True, 140.0)]
    s = summarise(records, max_steps=2)["rasls"]
    assert s["policies"] == ["seed0", "seed1"] and s["episodes"] == 4
    assert s["success_rate"] == 0.75
    assert s["per_policy"]["seed0"] == {"episodes": 2, "success_rate": 1.0,
                                        "exploration_time_s_mean": 110.0,
                                        "final_coverage_mean": 0.96}
    assert s["per_policy"]["seed1"]["success_rate"] == 0.5
    low, high = s["ci95"]["success_rate"]
    wilson = wilson_interval(3, 4)
    assert low <= wilson[0] and high >= wilson[1]
    t_low, t_high = s["ci95"]["exploration_time_s_mean"]
    assert 100.0 <= t_low < 165.0 < t_high <= 300.0
    row = table_markdown({"rasls": s}).strip().splitlines()[-1]
    assert row.endswith(f"| {100 * low:.1f}–{100 * high:.1f} | 2 | 4 |")
