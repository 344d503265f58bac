"""The waypoint environment: TorchRL and Gymnasium contracts, episodes, bad input."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
import torch
from conftest import box_room
from gymnasium.utils.env_checker import check_env
from tensordict import TensorDict
from torchrl.data import Unbounded
from torchrl.envs.utils import check_env_specs

from rasls.baselines.frontier import NearestFrontierPlanner
from rasls.config import ConfigError, EpisodeConfig, LidarConfig, WorldConfig, from_mapping
from rasls.env import RASLSEnv
from rasls.env.gym import GYM_ID, OfficeGymEnv, spec_to_space
from rasls.mapping import FREE, OCCUPIED, UNKNOWN
from rasls.navigation.navigator import NavigationStatus
from rasls.scene.embedded import load_embedded
from rasls.scene.model import SceneObject


def small_config(**episode) -> WorldConfig:
    return WorldConfig(episode=EpisodeConfig(**episode),
                       mapping=dataclasses.replace(WorldConfig().mapping, map_size_m=(6.0, 5.0)))


@pytest.fixture
def room_env():
    desk = SceneObject("office_desk", (4.0, 3.5), (1.4, 0.7, 0.75))
    env = RASLSEnv(box_room(6.0, 5.0, objects=(desk,), start=(1.0, 1.0, 0.0)),
                   small_config(max_decision_steps=4))
    yield env
    env.close()


def step(env: RASLSEnv, xy) -> TensorDict:
    return env.step(TensorDict({"action": torch.tensor(xy, dtype=torch.float32)}, []))["next"]


def test_check_env_specs(room_env):
    room_env.set_seed(0)
    check_env_specs(room_env)


def test_reset_observation_is_a_first_scan(room_env):
    td = room_env.reset(seed=0)
    belief = td["belief"].numpy()
    assert td["belief"].dtype == torch.uint8 and belief.shape == room_env.map_shape
    assert set(np.unique(belief)) <= {UNKNOWN, FREE, OCCUPIED}
    assert (belief == FREE).any() and (belief == OCCUPIED).any()
    assert 0.0 < float(td["coverage"]) < 1.0
    np.testing.assert_allclose(td["pose"].numpy(), [1.0, 1.0, 0.0], atol=1e-6)


def test_step_drives_to_the_waypoint_and_reports_travel(room_env):
    room_env.reset(seed=0)
    nxt = step(room_env, [3.0, 1.0])
    assert NavigationStatus(int(nxt["nav_status"])) == NavigationStatus.REACHED
    assert not bool(nxt["nav_failed"]) and not bool(nxt["collision"])
    np.testing.assert_allclose(nxt["pose"][:2].numpy(), [3.0, 1.0], atol=0.2)
    assert float(nxt["travel_m"]) == pytest.approx(2.0, abs=0.25)
    # Driving 2 m at <= 0.26 m/s takes at least 7.7 s of simulated time.
    assert float(nxt["elapsed_s"]) >= 2.0 / 0.26 - 0.2
    assert float(nxt["episode_travel_m"]) == pytest.approx(float(nxt["travel_m"]))
    assert float(nxt["reward"]) > 0  # new free area was seen on the way


def test_bad_waypoints_fail_the_step_without_crashing(room_env):
    room_env.reset(seed=0)
    outside = step(room_env, [5.9, -3.0])
    assert NavigationStatus(int(outside["nav_status"])) == NavigationStatus.GOAL_OUTSIDE_MAP
    assert bool(outside["nav_failed"]) and not bool(outside["done"])
    unseen = step(room_env, [5.6, 4.6])  # 5.7 m away, beyond the lidar's 3.5 m: still unknown
    assert NavigationStatus(int(unseen["nav_status"])) == NavigationStatus.GOAL_IN_OBSTACLE
    # Two failures in a row end the episode as a crash.
    assert bool(unseen["terminated"]) and bool(unseen["done"])
    assert float(unseen["travel_m"]) == 0.0
    with pytest.raises(ValueError, match="finite"):
        room_env.reset(seed=0)
        step(room_env, [float("nan"), 1.0])


def test_waypoint_inside_furniture_snaps_to_free_space(room_env):
    room_env.reset(seed=0)
    step(room_env, [2.5, 2.5])  # look at the desk (x 3.3..4.7, y 3.15..3.85) on the way
    row, col = room_env.grid.world_to_cell(np.array([4.0, 3.2]))
    assert room_env.sim.semantic.bits[row, col]  # the goal lies in the detected footprint
    nxt = step(room_env, [4.0, 3.2])  # inside the footprint, about 0.4 m from its inflated edge
    assert NavigationStatus(int(nxt["nav_status"])) == NavigationStatus.REACHED
    x, y = nxt["pose"][:2].tolist()
    assert y < 3.15 - 0.22 + 0.05  # stopped in front of the desk, not under it
    nav = room_env.world_config.navigation
    assert np.hypot(x - 4.0, y - 3.2) <= nav.goal_snap_radius_m + nav.goal_tolerance_m


def test_step_budget_truncates(room_env):
    td = room_env.reset(seed=0)
    for i in range(4):
        td = step(room_env, [1.0 + 0.5 * (i % 2), 1.0])
    assert bool(td["truncated"]) and not bool(td["terminated"]) and bool(td["done"])


def test_same_seed_same_trajectory():
    scene = load_embedded("val")[1]
    config = WorldConfig(lidar=LidarConfig(range_noise_std_m=0.02),
                         episode=EpisodeConfig(max_decision_steps=3))

    def rollout(seed: int) -> TensorDict:
        env = RASLSEnv(scene, config)
        env.set_seed(seed)
        td = env.rollout(3, NearestFrontierPlanner(env.grid))
        env.close()
        return td

    a, b, c = rollout(7), rollout(7), rollout(8)
    for key in (("next", "pose"), ("next", "coverage"), ("next", "belief")):
        assert torch.equal(a[key], b[key])
    assert not torch.equal(a["next", "belief"], c["next", "belief"])  # other lidar noise


WAYPOINTS = ((3.0, 1.0), (3.0, 3.0), (1.5, 3.5))
"""Free waypoints of the room fixture, driven in turn by the seeding tests."""


def seeded_run(seed: int | None) -> list[TensorDict]:
    """The first observation and the steps to :data:`WAYPOINTS` of a room environment built
    with ``seed``, with lidar noise large enough to show in the map."""
    config = dataclasses.replace(small_config(max_decision_steps=len(WAYPOINTS)),
                                 lidar=LidarConfig(range_noise_std_m=0.05))
    env = RASLSEnv(box_room(6.0, 5.0, start=(1.0, 1.0, 0.0)), config, seed=seed)
    try:
        return [env.reset(), *(step(env, xy) for xy in WAYPOINTS)]
    finally:
        env.close()


def test_the_seed_argument_reproduces_the_first_observation_and_the_rollout():
    a, b, c = seeded_run(7), seeded_run(7), seeded_run(8)
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        for key in x.keys():  # noqa: SIM118 (a TensorDict)
            assert torch.equal(x[key], y[key]), f"step {i}: {key!r} differs under one seed"
    assert torch.equal(a[0]["pose"], c[0]["pose"])  # the start pose is the scene's, unseeded
    assert not torch.equal(a[0]["belief"], c[0]["belief"])  # other lidar noise from the start
    assert not torch.equal(a[-1]["belief"], c[-1]["belief"])


def test_the_seed_argument_seeds_as_set_seed_does(room_env):
    room_env.set_seed(7)
    set_seed = [room_env.reset(), *(step(room_env, xy) for xy in WAYPOINTS[:1])]
    env = RASLSEnv(room_env.scene, room_env.world_config, seed=7)
    try:
        argument = [env.reset(), *(step(env, xy) for xy in WAYPOINTS[:1])]
    finally:
        env.close()
    for x, y in zip(set_seed, argument, strict=True):
        assert all(torch.equal(x[key], y[key]) for key in x.keys())  # noqa: SIM118


@pytest.mark.parametrize("seed", [-1, 1.5, "0", True])
def test_a_bad_seed_is_refused_by_name(room_env, seed):
    with pytest.raises(ValueError, match=r"seed must be a non-negative integer or None, got "):
        RASLSEnv(room_env.scene, room_env.world_config, seed=seed)
    with pytest.raises(ValueError, match=r"seed must be a non-negative integer"):
        room_env.reset(seed=seed)


def test_scenes_rotate_every_few_episodes_and_reseeding_restarts_the_rotation():
    scenes = load_embedded("val")[:2]
    env = RASLSEnv(scenes, WorldConfig(episode=EpisodeConfig(episodes_per_scene=2)))
    env.set_seed(0)
    names = []
    for _ in range(5):
        env.reset()
        assert env.sim.scene is env.scene
        names.append(env.scene.name)
    first, second = scenes[0].name, scenes[1].name
    assert names == [first, first, second, second, first]
    env.reset()
    env.reset()  # now on the second scene
    assert env.sim.scene.name == second
    td = env.reset(seed=0)
    assert env.sim.scene.name == first and env.scene.name == first
    assert int(td["decision_step"]) == 0
    env.close()


def test_scenes_must_share_their_minimum_corner():
    a = box_room(4.0, 3.0)
    b = dataclasses.replace(box_room(4.0, 3.0), bounds=((1.0, 0.0), (5.0, 3.0)))
    with pytest.raises(ValueError, match="minimum corner"):
        RASLSEnv([a, b], small_config())


def test_decision_step_counts_decisions(room_env):
    assert int(room_env.reset(seed=0)["decision_step"]) == 0
    assert int(step(room_env, [2.0, 1.0])["decision_step"]) == 1
    assert int(step(room_env, [2.5, 1.0])["decision_step"]) == 2


def test_scene_larger_than_the_map_is_refused():
    big = box_room(20.0, 5.0)
    with pytest.raises(ValueError, match="larger than the map"):
        RASLSEnv(big)


def test_action_of_the_wrong_shape_is_refused_by_name(room_env):
    room_env.reset(seed=0)
    with pytest.raises(ValueError, match=r"'action' must be .* shape \(2,\)"):
        room_env._step(TensorDict({"action": torch.zeros(3)}, []))


def test_config_values_out_of_range_are_refused_by_name():
    with pytest.raises(ConfigError, match=r"^lidar\.max_range_m = -1\.0: must be a finite "):
        from_mapping(WorldConfig, {"lidar": {"max_range_m": -1}})
    with pytest.raises(ConfigError, match=r"^lidar\.beams: unknown key; known keys here: "):
        from_mapping(WorldConfig, {"lidar": {"beams": 10}})
    with pytest.raises(ConfigError, match=r"^EpisodeConfig\.success_coverage = 1\.5"):
        EpisodeConfig(success_coverage=1.5)
    with pytest.raises(ConfigError, match=r"^lidar = 5: must be a mapping of LidarConfig"):
        from_mapping(WorldConfig, {"lidar": 5})
    with pytest.raises(ConfigError, match=r"timeout_s = inf: must be a finite positive"):
        from_mapping(WorldConfig, {"navigation": {"timeout_s": float("inf")}})
    with pytest.raises(ConfigError, match="control_period_s = True"):
        from_mapping(WorldConfig, {"robot": {"control_period_s": True}})


def test_gymnasium_registration_passes_the_checker():
    env = gym.make(GYM_ID, scenes="val",
                   config={"episode": {"max_decision_steps": 3}}).unwrapped
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert obs["belief"].dtype == np.uint8 and info["scene"] == "office_val_00"
    assert env.observation_space["belief"].dtype == np.uint8
    assert env.observation_space["decision_step"] == gym.spaces.Discrete(4)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert isinstance(reward, float) and isinstance(terminated, bool)
    assert isinstance(truncated, bool) and set(obs) == set(env.observation_space.spaces)
    assert obs in env.observation_space and obs["decision_step"] == 1
    env.close()
    assert env.env.sim is None  # the pybullet world is closed with the Gymnasium env


def test_gymnasium_reset_seed_reproduces_the_episode(room_env):
    env = OfficeGymEnv(room_env.scene, small_config(max_decision_steps=4))
    action = np.array([3.0, 1.0], dtype=np.float32)
    try:
        first = [env.reset(seed=3)[0], env.step(action)[0]]
        again = [env.reset(seed=3)[0], env.step(action)[0]]
    finally:
        env.close()
    for a, b in zip(first, again, strict=True):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_gymnasium_id_registers_on_importing_the_gym_module_only():
    """``import rasls.env`` leaves Gymnasium unimported; ``module:id`` in ``gym.make`` works."""
    probe = ("import sys, rasls.env\n"
             "assert 'gymnasium' not in sys.modules, 'rasls.env imported gymnasium'\n"
             "import gymnasium as gym\n"
             "assert 'rasls/Office-v0' not in gym.registry\n"
             "env = gym.make('rasls.env.gym:rasls/Office-v0', scenes='val')\n"
             "env.close()\n")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0, done.stderr


def test_a_spec_without_a_gymnasium_space_is_refused_by_name():
    with pytest.raises(TypeError,
                       match=r"no Gymnasium space for 'counts', a .* dtype torch\.int64"):
        spec_to_space("counts", Unbounded(shape=(3,), dtype=torch.int64))


def test_torchrl_register_gym_does_not_fit(room_env):
    """TorchRL's own registration, checked for what :mod:`rasls.env.gym` says it lacks: when
    this fails, ``EnvBase.register_gym`` may replace the hand-written wrapper."""
    gym_id = "rasls/TorchRLRegisterGymProbe-v0"
    scene, config = room_env.scene, small_config(max_decision_steps=4)
    RASLSEnv.register_gym(gym_id, entry_point=lambda: RASLSEnv(scene, config), to_numpy=True)
    try:
        env = gym.make(gym_id, disable_env_checker=True).unwrapped
        obs, _ = env.reset(seed=0)
        assert env.observation_space["belief"].dtype == np.float32  # the map is uint8
        assert obs["belief"].dtype == np.uint8
        assert env.observation_space["collision"] == gym.spaces.Discrete(2)
        assert obs["collision"].shape == (1,)
        assert obs not in env.observation_space
        _, reward, terminated, truncated, _ = env.step(np.array([3.0, 1.0], np.float32))
        assert reward.shape == terminated.shape == truncated.shape == (1,)
        with pytest.raises(AssertionError, match="not within the observation space"):
            check_env(env, skip_render_check=True)
        env.close()
        assert env.torchrl_env.sim is not None  # close() left the pybullet world open
        env.torchrl_env.close()
    finally:
        del gym.registry[gym_id]


def test_frontier_baseline_explores_a_small_validation_scene():
    scene = min(load_embedded("val"), key=lambda s: s.size_m[0] * s.size_m[1])
    env = RASLSEnv(scene)
    env.set_seed(0)
    rollout = env.rollout(64, NearestFrontierPlanner(env.grid))
    env.close()
    final = rollout[-1]["next"]
    assert float(final["coverage"]) >= 0.95
    assert bool(final["terminated"])
    assert rollout.shape[0] < 64


def test_episode_renders_to_png(room_env, tmp_path):
    room_env.set_seed(0)
    rollout = room_env.rollout(2, NearestFrontierPlanner(room_env.grid))
    decisions = room_env.decision_points_xy
    assert decisions.shape == (rollout.shape[0] + 1, 2)
    np.testing.assert_allclose(decisions[1:], rollout["next", "pose"][:, :2].numpy(), atol=1e-5)
    trajectory = room_env.episode_trajectory_xy
    driven = np.linalg.norm(np.diff(trajectory, axis=0), axis=1).sum()
    assert driven == pytest.approx(float(rollout[-1]["next", "episode_travel_m"]), rel=1e-5)
    out = room_env.render_episode(tmp_path / "episode.png")
    assert out.stat().st_size > 10_000
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
