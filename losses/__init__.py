"""RASLS losses (TorchRL)."""

from .masked_sac import (
    MaskedDiscreteSACLoss,
    make_masked_sac_loss,
    masked_policy,
    per_sample_target_entropy,
)
from .shared_sac import SharedTrunkSACLoss

__all__ = [
    "MaskedDiscreteSACLoss",
    "SharedTrunkSACLoss",
    "make_masked_sac_loss",
    "masked_policy",
    "per_sample_target_entropy",
]
