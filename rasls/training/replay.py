"""The replay buffer of graph transitions: what is stored, and how compactly.

A transition keeps what the policy and the critic read (the graph observation before and after
the step), the action, the step's reward and done flags and its simulated duration (for a
discount per second); the raw belief and semantic maps,
poses and logging entries are left out. Two entries are stored in a compact form by
:class:`GraphReplayCompression` and restored on sampling:

- ``neighbors`` (``int64 [N, k]``, 144 KB at 900 nodes and k = 20) is not stored at all: it is a
  function of the active-node mask and the lattice (:meth:`ViewpointGraph.neighbors_for`);
- ``neighbor_mask`` (``bool [N, k]``) is stored bit-packed (``uint8 [N * k / 8]``).

At 900 nodes, k = 20 and five node features a transition then takes about 43 KB.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import LazyTensorStorage, RandomSampler, TensorDictReplayBuffer
from torchrl.envs.transforms import Transform

from rasls.models import OBSERVATION_KEYS
from rasls.transforms import ViewpointGraph
from rasls.transforms import keys as K
from rasls.transforms.penalties import STEP_TIME_KEY

STEP_KEYS = ("reward", "done", "terminated", "truncated", STEP_TIME_KEY)
"""Entries of ``"next"`` kept besides the observation (``elapsed_s``: the step's drive, seconds,
which ``loss.gamma_per_second`` reads)."""
PACKED_MASK = "neighbor_mask_bits"
"""Storage key of the bit-packed ``neighbor_mask``."""


def transition_keys() -> list[str | tuple[str, str]]:
    """The entries of a collected step that the replay buffer keeps."""
    keys: list[str | tuple[str, str]] = [*OBSERVATION_KEYS, "action"]
    keys += [("next", key) for key in (*OBSERVATION_KEYS, *STEP_KEYS)]
    return keys


class GraphReplayCompression(Transform):
    """Compact storage of graph observations in a replay buffer (its inverse runs on ``extend``,
    its forward on ``sample``): ``neighbors`` dropped and rebuilt from ``node_mask``,
    ``neighbor_mask`` bit-packed; applied to the root and to ``"next"``.

    Args:
        graph: the :class:`~rasls.transforms.ViewpointGraph` whose lattice produced the
            observations (:func:`rasls.env.chain.viewpoint_graph` builds the chain's).

    Example:
        >>> from rasls.mapping.grid import GridGeometry
        >>> from tensordict import TensorDict
        >>> graph = ViewpointGraph(GridGeometry(0.0, 0.0, 0.05, 60, 60), (4, 4), k=3)
        >>> mask = torch.zeros(2, 16, dtype=torch.bool); mask[:, :6] = True
        >>> nb = torch.as_tensor(graph.neighbors_for(mask.numpy()))
        >>> td = TensorDict({"node_mask": mask, "neighbors": nb,
        ...                  "neighbor_mask": torch.ones(2, 16, 3, dtype=torch.bool)}, [2])
        >>> compression = GraphReplayCompression(graph)
        >>> stored = compression.inv(td.clone())
        >>> "neighbors" in stored.keys(), stored["neighbor_mask_bits"].shape
        (False, torch.Size([2, 6]))
        >>> restored = compression(stored)
        >>> bool((restored["neighbors"] == nb).all()), bool(restored["neighbor_mask"].all())
        (True, True)
    """

    def __init__(self, graph: ViewpointGraph) -> None:
        super().__init__(in_keys=[], out_keys=[])
        self.graph = graph

    def _prefixes(self, tensordict: TensorDictBase) -> list[tuple[str, ...]]:
        return [()] + ([("next",)] if "next" in tensordict else [])

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        for prefix in self._prefixes(tensordict):
            mask = tensordict.get((*prefix, K.NEIGHBOR_MASK))
            flat = mask.reshape(*mask.shape[:-2], -1).cpu().numpy()
            tensordict.set((*prefix, PACKED_MASK), torch.from_numpy(np.packbits(flat, axis=-1)))
            del tensordict[(*prefix, K.NEIGHBOR_MASK)]
            del tensordict[(*prefix, K.NEIGHBORS)]
        return tensordict

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        n, k = self.graph.num_nodes, self.graph.k
        for prefix in self._prefixes(tensordict):
            bits = tensordict.get((*prefix, PACKED_MASK)).cpu().numpy()
            mask = np.unpackbits(bits, axis=-1, count=n * k).astype(bool)
            tensordict.set((*prefix, K.NEIGHBOR_MASK),
                           torch.from_numpy(mask.reshape(*bits.shape[:-1], n, k)))
            node_mask = tensordict.get((*prefix, K.NODE_MASK)).cpu().numpy()
            tensordict.set((*prefix, K.NEIGHBORS),
                           torch.from_numpy(self.graph.neighbors_for(node_mask)))
            del tensordict[(*prefix, PACKED_MASK)]
        return tensordict

    _call = forward


def make_replay_buffer(graph: ViewpointGraph, capacity: int, batch_size: int
                       ) -> TensorDictReplayBuffer:
    """A uniform replay buffer of ``capacity`` compact graph transitions (prioritised replay's
    compiled kernel does not load with torch 2.13)."""
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(capacity), sampler=RandomSampler(),
                                    batch_size=batch_size)
    buffer.append_transform(GraphReplayCompression(graph))
    return buffer


def bytes_per_transition(buffer: TensorDictReplayBuffer) -> float:
    """Storage bytes per stored transition (after compression)."""
    stored = len(buffer)
    if stored == 0:
        raise ValueError("bytes_per_transition: the replay buffer is empty")
    data = buffer.storage[:stored]
    total = sum(t.numel() * t.element_size() for t in data.values(True, True))
    return total / stored


def save_replay(buffer: TensorDictReplayBuffer, path: Path) -> None:
    """Write the filled part of the buffer's storage (already compact) and its writer's cursor;
    ``dumps`` would write the whole preallocated capacity.

    ``storage[:stored]`` is a view of the preallocated tensors, and ``torch.save`` writes a
    view's whole underlying storage: the clone makes the file grow with the fill, not the
    capacity."""
    stored = len(buffer)
    data = buffer.storage[:stored].clone().to_dict() if stored else None  # plain: weights-only
    torch.save({"len": stored, "data": data, "writer": buffer.writer.state_dict()}, path)


def load_replay(buffer: TensorDictReplayBuffer, path: Path) -> None:
    """Restore what :func:`save_replay` wrote into an empty buffer of the same capacity."""
    try:
        saved = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises many types for a damaged file
        raise ValueError(f"{path}: not a readable replay file ({type(err).__name__}: {err})"
                         ) from err
    stored = saved["len"]
    capacity = buffer.storage.max_size
    if stored > capacity:
        raise ValueError(f"{path}: {stored} stored transitions exceed the replay capacity "
                         f"{capacity}")
    if stored:
        buffer.storage.set(torch.arange(stored), TensorDict(saved["data"], batch_size=[stored]))
    buffer.writer.load_state_dict(saved["writer"])
