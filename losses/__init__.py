"""RASLS losses (TorchRL)."""

from .masked_sac import MaskedDiscreteSACLoss, make_masked_sac_loss

__all__ = ["MaskedDiscreteSACLoss", "make_masked_sac_loss"]
