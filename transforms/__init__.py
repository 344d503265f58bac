"""RASLS observation and reward transforms (TorchRL)."""
