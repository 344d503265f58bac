"""Sizes of the attention policy and critic networks, and their named presets."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["ATTENTION_KINDS", "PRESETS", "ModelConfig", "model_config"]

ATTENTION_KINDS = ("sparse", "dense", "gather")
"""The encoder's computations of the same neighbourhood attention."""


def _positive_int(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"ModelConfig.{name} must be a positive int, got {value!r}")


@dataclass(frozen=True)
class ModelConfig:
    """Sizes of the ARiADNE-style attention encoder-decoder (shared by actor and critic).

    Args:
        embed_dim: width ``d`` of the node embeddings (and of every attention layer).
        num_layers: encoder layers (graph-neighbourhood attention + feed-forward each).
        num_heads: attention heads; must divide ``embed_dim``.
        ff_multiplier: hidden width of the feed-forward blocks, as a multiple of ``embed_dim``.
        logit_clip: the pointer's logits are ``logit_clip * tanh(score)`` (bounded in
            ``[-logit_clip, logit_clip]``, as in ARiADNE); ``0`` leaves the scaled dot product
            unbounded.
        attention: how the encoder computes its neighbourhood attention, with the same
            result: ``"sparse"`` (fused CPU kernels over each node's slot list; the dense form
            on a GPU), ``"dense"`` (a masked fused attention over each sample's active nodes)
            or ``"gather"`` (each node's slots gathered); see
            :class:`rasls.models.attention.GraphBackbone`.
        attention_bucket_samples: the dense form pads a batch of mixed graph sizes in
            buckets of at least this many samples, sorted by their active nodes (its cost
            grows with the square of the padded size); it changes the speed, not the result.

    Example:
        >>> ModelConfig(embed_dim=32, num_layers=1, num_heads=4).head_dim
        8
        >>> ModelConfig(embed_dim=30, num_layers=1, num_heads=4)
        Traceback (most recent call last):
        ...
        ValueError: ModelConfig.embed_dim (30) must be divisible by ModelConfig.num_heads (4)
    """

    embed_dim: int = 128
    num_layers: int = 6
    num_heads: int = 8
    ff_multiplier: int = 4
    logit_clip: float = 10.0
    attention: str = "sparse"
    attention_bucket_samples: int = 16

    def __post_init__(self) -> None:
        for name in ("embed_dim", "num_layers", "num_heads", "ff_multiplier",
                     "attention_bucket_samples"):
            _positive_int(name, getattr(self, name))
        if self.embed_dim % self.num_heads:
            raise ValueError(
                f"ModelConfig.embed_dim ({self.embed_dim}) must be divisible by "
                f"ModelConfig.num_heads ({self.num_heads})")
        clip = self.logit_clip
        if (isinstance(clip, bool) or not isinstance(clip, (int, float))
                or not math.isfinite(clip) or clip < 0):
            raise ValueError(
                f"ModelConfig.logit_clip must be a finite number >= 0, got {clip!r}")
        if self.attention not in ATTENTION_KINDS:
            raise ValueError(f"ModelConfig.attention must be one of {ATTENTION_KINDS}, got "
                             f"{self.attention!r}")

    @property
    def head_dim(self) -> int:
        """Width of one attention head, ``embed_dim // num_heads``."""
        return self.embed_dim // self.num_heads


PRESETS: dict[str, ModelConfig] = {
    # ARiADNE's sizes: 128-wide embeddings, 6 encoder layers, 8 heads.
    "paper": ModelConfig(embed_dim=128, num_layers=6, num_heads=8),
    # Small enough for CPU rollouts: under 10 ms per actor step at 900 nodes on one thread.
    "cpu": ModelConfig(embed_dim=48, num_layers=2, num_heads=2, ff_multiplier=2),
}
"""Named model sizes; ``model_config`` resolves a name to one."""


def model_config(preset_or_config: str | ModelConfig) -> ModelConfig:
    """Resolve a preset name (a key of ``PRESETS``) or pass a ``ModelConfig`` through.

    Example:
        >>> model_config("paper").embed_dim
        128
        >>> model_config(ModelConfig(embed_dim=16, num_layers=1, num_heads=2)).num_layers
        1
    """
    if isinstance(preset_or_config, ModelConfig):
        return preset_or_config
    if isinstance(preset_or_config, str):
        try:
            return PRESETS[preset_or_config]
        except KeyError:
            raise ValueError(
                f"unknown model preset {preset_or_config!r}; choose one of "
                f"{sorted(PRESETS)}") from None
    raise TypeError(
        f"expected a preset name or a ModelConfig, got {type(preset_or_config).__name__}")
