"""RASLS losses (TorchRL)."""
