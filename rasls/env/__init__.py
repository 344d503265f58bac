"""The waypoint environment and its simulation.

:class:`RASLSEnv` is the TorchRL environment; its Gymnasium registration, ``rasls/Office-v0``,
lives in :mod:`rasls.env.gym` and is made by importing that module, so that importing this
package does not import Gymnasium.
"""

from rasls.env.waypoint_env import RASLSEnv

__all__ = ["RASLSEnv"]
