"""The Hydra configs of ``python -m rasls.train`` (one folder per config group), and the names
each group offers."""

from __future__ import annotations

from importlib import resources


def group_options(group: str) -> list[str]:
    """The names a config group takes (``experiment=``, ``chain=``): the files of
    ``configs/<group>/``.

    Example:
        >>> group_options("chain")
        ['paper', 'reach', 'reach_path', 'reach_unvisited']
    """
    folder = resources.files(__name__).joinpath(group)
    return sorted(p.name.removesuffix(".yaml") for p in folder.iterdir()
                  if p.name.endswith(".yaml"))
