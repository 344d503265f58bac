"""The waypoint environment (TorchRL and Gymnasium) and its simulation."""

import gymnasium as _gym

from rasls.env.waypoint_env import RASLSEnv

GYM_ID = "rasls/Office-v0"

if GYM_ID not in _gym.registry:
    _gym.register(id=GYM_ID, entry_point="rasls.env.gym:OfficeGymEnv")

__all__ = ["GYM_ID", "RASLSEnv"]
