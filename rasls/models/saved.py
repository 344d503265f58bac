"""Trained policies as small files: the actor's weights and what rebuilds it.

``policy.pt`` holds ``{"format", "model", "num_features", "k", "chain", "world", "actor"}``:
the :class:`~rasls.models.ModelConfig` fields, the observation sizes, the transform chain and the
:class:`~rasls.config.WorldConfig` overrides the policy was trained with (so evaluation builds the
same observations and the same SLAM back end) and the actor's ``state_dict``. Files written
before ``world`` was recorded load with ``world == {}`` (the defaults: the oracle back end), and
files whose chain does not record ``far_slots`` with ``far_slots = 0``: they were trained before
the far decision slots existed, on the paper's nearest-neighbour slots; and those that do not
record ``far_order`` with ``far_order = "utility"``, the only order before it was a setting,
and those that do not record ``path_feature``, ``mask_visited_slots`` or ``budget_feature``
without that feature or mask (:data:`LEGACY_CHAIN`).
Training writes one into every run folder (``rasls.train``); it is what users start from.

Everything but the weights is plain data (dicts, lists, strings, numbers), so a file loads with
``torch.load(weights_only=True)``: opening a policy file runs no pickled code.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from torchrl.modules import ProbabilisticActor

from rasls.models.config import ModelConfig
from rasls.models.policy import make_actor

POLICY_FORMAT = "rasls-policy/1"

LEGACY_CHAIN = {"far_slots": 0, "far_order": "utility", "path_feature": False,
                "mask_visited_slots": False, "budget_feature": False}
"""Chain settings of policy files (and run configs) that predate them (added where the file
lacks the key)."""


def with_legacy_chain(chain: Mapping[str, Any]) -> dict[str, Any]:
    """``chain`` with each setting it lacks taken from :data:`LEGACY_CHAIN`: the value a policy
    file or a run config written before that setting existed was trained with.

    Example:
        >>> with_legacy_chain({"far_slots": 8})["far_slots"], with_legacy_chain({})["far_slots"]
        (8, 0)
    """
    return {**LEGACY_CHAIN, **chain}


def save_policy(path: Path, actor: ProbabilisticActor, config: ModelConfig, num_features: int,
                k: int, chain: dict[str, Any] | None = None,
                world: dict[str, Any] | None = None) -> Path:
    """Write ``actor`` (built by :func:`make_actor` with ``config``) to ``path`` atomically."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save({"format": POLICY_FORMAT, "model": dataclasses.asdict(config),
                "num_features": int(num_features), "k": int(k), "chain": dict(chain or {}),
                "world": dict(world or {}),
                "actor": actor.state_dict()}, tmp)
    tmp.replace(path)
    return path


def load_policy(path: Path) -> tuple[ProbabilisticActor, dict[str, Any]]:
    """The actor saved at ``path`` and the file's metadata (``model``, ``num_features``, ``k``,
    ``chain``, ``world``); a file that is not a saved policy raises ``ValueError`` naming it."""
    path = Path(path)
    try:
        saved = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises many types for a damaged file
        raise ValueError(f"{path}: not a readable policy file ({type(err).__name__}: {err})"
                         ) from err
    if not isinstance(saved, dict) or saved.get("format") != POLICY_FORMAT:
        raise ValueError(f"{path}: not a {POLICY_FORMAT} file")
    actor = make_actor(ModelConfig(**saved["model"]), saved["num_features"], saved["k"])
    try:
        actor.load_state_dict(saved["actor"])
    except RuntimeError as err:
        raise ValueError(f"{path}: the weights do not match the saved model ({err})") from err
    meta = {key: saved[key] for key in ("model", "num_features", "k")}
    meta["chain"] = with_legacy_chain(saved["chain"])
    meta["world"] = saved.get("world", {})
    return actor, meta
