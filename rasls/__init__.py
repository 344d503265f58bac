"""RASLS: reinforcement-learning active SLAM with layout semantics."""

__version__ = "0.1.0"
