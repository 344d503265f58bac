"""ARiADNE-style attention encoder-decoder over the viewpoint graph (plain ``nn.Module``\\ s).

Every network here takes the observation tensors of ``rasls.transforms.GraphAugmentation``
with any leading batch shape ``[*B]`` (``[]``, ``[B]``, ``[B, T]``, ...), flattened internally:

- ``node_features`` ``float32 [*B, N, F]`` (zeros for inactive nodes);
- ``node_mask`` ``bool [*B, N]`` active nodes;
- ``neighbors`` ``int64 [*B, N, k]`` lattice indices of each node's ``k`` nearest nodes;
- ``neighbor_mask`` ``bool [*B, N, k]`` valid slots (edges);
- ``current_node`` ``int64 [*B, 1]`` the robot's node, in ``[0, N)``.

*Encoder*: ``Linear(F, d)`` then ``num_layers`` pre-norm transformer layers in which each node
(query) attends only to itself and its valid neighbour slots (keys and values gathered through
``neighbors``): ``O(N k d)`` per layer, no dense ``N x N`` attention. A slot is a key only when
``neighbor_mask`` holds it *and* its node is active; the node itself is always a key, so no
attention row is empty. A masked-out slot's index is replaced by the node's own, so an active
node never gathers an inactive node or the content of a masked-out slot: neither reaches an
active node's result. Inactive nodes' embeddings are zeroed on input and on output.

The current node counts as active even when ``node_mask`` says otherwise (the environment's
fallback when no node is active), so the decoder's query is never a masked-out node.

*Decoder*: the current node's embedding attends (multi-head, pre-norm, with feed-forward) to all
active nodes, giving a context ``c``; the state vector is ``[c, h_current]`` (``2 d``).

*Heads* over the current node's ``k`` slots, whose keys are the encoded embeddings of
``neighbors[current_node]``: :class:`PointerActorNet` scores them with a single-head pointer
(``logit_clip * tanh(q . k / sqrt(d))``) into ``logits [*B, k]``; :class:`QValueNet` (separate
weights, same encoder/decoder) maps ``[state, slot key]`` through an MLP to one Q per slot,
``action_value [*B, k]``. Neither applies ``action_mask``: the actor's distribution does.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from rasls.models.config import ModelConfig

__all__ = [
    "DecoderLayer",
    "GraphBackbone",
    "NeighbourhoodAttentionLayer",
    "PointerActorNet",
    "QValueNet",
]


def _feed_forward(embed_dim: int, multiplier: int) -> nn.Sequential:
    hidden = embed_dim * multiplier
    return nn.Sequential(nn.Linear(embed_dim, hidden), nn.ReLU(), nn.Linear(hidden, embed_dim))


class _FoldedAttention(nn.Module):
    """The projections shared by the encoder and decoder layers, with the key projection folded
    into the query and the value projection applied after the weighted sum (see
    :class:`NeighbourhoodAttentionLayer`), and the pre-norm feed-forward residual."""

    def __init__(self, embed_dim: int, num_heads: int, ff_multiplier: int) -> None:
        super().__init__()
        self.num_heads = num_heads
        self.head_dim = embed_dim // num_heads
        self.query = nn.Linear(embed_dim, embed_dim)
        self.key = nn.Linear(embed_dim, embed_dim, bias=False)
        self.value = nn.Linear(embed_dim, embed_dim)
        self.out = nn.Linear(embed_dim, embed_dim)
        self.norm_ff = nn.LayerNorm(embed_dim)
        self.ff = _feed_forward(embed_dim, ff_multiplier)

    def _query_keys(self, y: Tensor) -> Tensor:
        """``[h, R, d]``: each row's per-head query mapped back through the key projection, so
        that a score is a product with a normalised input ``y`` (``[R, d]``) directly."""
        h, hd, d = self.num_heads, self.head_dim, y.shape[-1]
        q = self.query(y).view(-1, h, hd).transpose(0, 1)  # [h, R, hd]
        return torch.bmm(q, self.key.weight.view(h, hd, d))

    def _attended(self, mixed: Tensor) -> Tensor:
        """``[R, d]``: the value projection of per-head weighted input sums ``mixed [R, h, d]``
        (weights summing to 1, so the bias is added once)."""
        h, hd, d = self.num_heads, self.head_dim, mixed.shape[-1]
        w_value = self.value.weight.view(h, hd, d).transpose(1, 2)  # [h, d, hd]
        attended = torch.bmm(mixed.transpose(0, 1), w_value).transpose(0, 1)  # [R, h, hd]
        return attended.reshape(-1, d) + self.value.bias

    def _residual(self, x: Tensor, attended: Tensor) -> Tensor:
        x = x + self.out(attended)
        return x + self.ff(self.norm_ff(x))


class NeighbourhoodAttentionLayer(_FoldedAttention):
    """One pre-norm encoder layer: each node attends to the ``S`` nodes of its slot list.

    ``forward(x, slots, slot_bias)`` with ``M = B * N`` rows:

    - ``x`` ``float [B, N, d]``;
    - ``slots`` ``int64 [M, S]``: rows of ``x.reshape(M, d)`` (batch offsets included);
    - ``slot_bias`` ``float [S, M, 1]``: ``0`` on valid slots, ``-inf`` on masked ones (at least
      one valid slot per node), slot-major.

    Returns ``float [B, N, d]``. Rows of inactive nodes are computed but never read by an active
    node when their slots are masked (they then point at the node itself).

    Standard multi-head attention (query, key, value and output projections), computed so that
    only the normalised inputs are gathered (one ``M x S x d`` tensor): the key projection is
    folded into the query (``q_h . W_h y = (W_h^T q_h) . y``; the key bias shifts every score of
    a row equally and cancels in the softmax) and the value projection is applied after the
    weighted sum (``sum_s w_s (W_h y_s + b_h) = W_h (sum_s w_s y_s) + b_h``, the weights summing
    to 1). Only batched matrix products and index_select: ``vmap`` (TorchRL's ensembles of Q
    networks) has batching rules for all of them.
    """

    def __init__(self, embed_dim: int, num_heads: int, ff_multiplier: int) -> None:
        super().__init__(embed_dim, num_heads, ff_multiplier)
        self.norm_attn = nn.LayerNorm(embed_dim)

    def forward(self, x: Tensor, slots: Tensor, slot_bias: Tensor) -> Tensor:
        b, n, d = x.shape
        m, s = slots.shape
        y = self.norm_attn(x).reshape(m, d)
        qk = self._query_keys(y)  # [h, M, d]
        gathered = y.index_select(0, slots.reshape(-1)).view(m, s, d)
        scores = torch.bmm(gathered, qk.permute(1, 2, 0))  # [M, S, h]
        scores = torch.add(slot_bias, scores.transpose(0, 1),
                           alpha=1.0 / math.sqrt(self.head_dim))
        weights = torch.softmax(scores, dim=0)  # [S, M, h]; masked slots exactly 0
        mixed = torch.bmm(weights.permute(1, 2, 0), gathered)  # [M, h, d]
        return self._residual(x, self._attended(mixed).view(b, n, d))


class DecoderLayer(_FoldedAttention):
    """Pre-norm multi-head attention of one query per sample over all active nodes.

    ``forward(query, nodes, node_bias)``: ``query`` ``float [B, d]``; ``nodes`` ``float [B, N,
    d]``; ``node_bias`` ``float [B, N, 1]``, ``0`` for active nodes and ``-inf`` for the others
    (at least one active per row). Returns ``float [B, d]``.

    Standard multi-head attention with feed-forward, the key projection folded into the query
    and the value projection applied after the weighted sum (as in
    :class:`NeighbourhoodAttentionLayer`), so that the ``N`` nodes cost two ``[N, d] x [d, h]``
    products instead of a ``[N, d] x [d, 2 d]`` key/value projection.
    """

    def __init__(self, embed_dim: int, num_heads: int, ff_multiplier: int) -> None:
        super().__init__(embed_dim, num_heads, ff_multiplier)
        self.norm_query = nn.LayerNorm(embed_dim)
        self.norm_nodes = nn.LayerNorm(embed_dim)

    def forward(self, query: Tensor, nodes: Tensor, node_bias: Tensor) -> Tensor:
        y = self.norm_nodes(nodes)
        qk = self._query_keys(self.norm_query(query)).transpose(0, 1)  # [B, h, d]
        scores = torch.bmm(y, qk.transpose(1, 2))  # [B, N, h]
        scores = torch.add(node_bias, scores, alpha=1.0 / math.sqrt(self.head_dim))
        weights = torch.softmax(scores, dim=1)  # inactive nodes: exactly 0
        mixed = torch.bmm(weights.transpose(1, 2), y)  # [B, h, d]
        return self._residual(query, self._attended(mixed))


class GraphBackbone(nn.Module):
    """Embedding, neighbourhood-attention encoder and current-node decoder.

    ``forward(node_features, node_mask, neighbors, neighbor_mask, current_node)`` takes
    flattened inputs (``[B, N, F]``, ``[B, N]``, ``[B, N, k]``, ``[B, N, k]``, ``[B]``) and
    returns ``(state, slot_keys)``: ``float [B, 2 d]`` (decoder context and current node
    embedding) and ``float [B, k, d]`` (encoded embeddings of ``neighbors[current_node]``).
    """

    def __init__(self, config: ModelConfig, num_features: int) -> None:
        super().__init__()
        if isinstance(num_features, bool) or not isinstance(num_features, int) \
                or num_features < 1:
            raise ValueError(f"num_features must be a positive int, got {num_features!r}")
        d = config.embed_dim
        self.num_features = num_features
        self.num_heads = config.num_heads
        self.embed = nn.Linear(num_features, d)
        self.layers = nn.ModuleList(
            NeighbourhoodAttentionLayer(d, config.num_heads, config.ff_multiplier)
            for _ in range(config.num_layers))
        self.norm_out = nn.LayerNorm(d)
        self.decoder = DecoderLayer(d, config.num_heads, config.ff_multiplier)

    def _can_compact(self, node_features: Tensor) -> bool:
        """Whether the encoder may run on the active rows alone (a data-dependent shape, which
        ``torch.export`` and ``vmap`` over parameters cannot trace)."""
        batched = torch._C._functorch.is_batchedtensor
        return not (torch.compiler.is_exporting() or batched(node_features)
                    or batched(self.embed.weight))

    def forward(self, node_features: Tensor, node_mask: Tensor, neighbors: Tensor,
                neighbor_mask: Tensor, current_node: Tensor) -> tuple[Tensor, Tensor]:
        b, n, _ = node_features.shape
        k = neighbors.shape[-1]
        device = node_features.device
        batch = torch.arange(b, device=device)
        nodes = torch.arange(n, device=device)
        is_current = nodes.unsqueeze(0) == current_node.unsqueeze(-1)  # [B, N]
        active = node_mask | is_current

        # Slot lists: the node itself, then its k slots; invalid slots point at the node.
        self_index = nodes.view(1, n, 1).expand(b, n, 1)
        valid = neighbor_mask & active.unsqueeze(-1)
        safe = torch.where(valid, neighbors, self_index)
        valid = valid & active.gather(1, safe.reshape(b, n * k)).view(b, n, k)
        m, s = b * n, k + 1
        slots = (torch.cat([self_index, safe], dim=-1) + (batch * n).view(b, 1, 1)).view(m, s)
        valid_slots = torch.cat([torch.ones_like(valid[..., :1]), valid], dim=-1).view(m, s)
        slot_bias = torch.where(valid_slots.t(), 0.0, float("-inf")).to(
            node_features.dtype).unsqueeze(-1)  # [S, M, 1], slot-major

        if self._can_compact(node_features):
            # Only active rows: inactive nodes are never read by an active one, so the encoder
            # runs on the active nodes of the whole batch as one list (same result, and much
            # cheaper: a 10 m office on a 16 m map activates at most a third of the lattice).
            rows = active.reshape(-1).nonzero().squeeze(-1)  # [A]
            position = torch.full((m,), -1, dtype=torch.int64, device=device)
            position[rows] = torch.arange(rows.numel(), device=device)
            compact_slots = position[slots[rows]]  # valid slots point at active rows
            compact_bias = slot_bias[:, rows]
            x = self.embed(node_features.reshape(m, -1)[rows]).unsqueeze(0)
            for layer in self.layers:
                x = layer(x, compact_slots, compact_bias)
            x = x.new_zeros(m, x.shape[-1]).index_copy(0, rows, self.norm_out(x[0]))
            x = x.view(b, n, -1)
        else:  # under torch.export or vmap: fixed shapes, inactive rows computed and zeroed
            x = self.embed(node_features)
            x = torch.where(active.unsqueeze(-1), x, 0.0)
            for layer in self.layers:
                x = layer(x, slots, slot_bias)
            x = torch.where(active.unsqueeze(-1), self.norm_out(x), 0.0)

        current_embedding = x[batch, current_node]  # [B, d]
        node_bias = torch.where(active, 0.0, float("-inf")).to(x.dtype).unsqueeze(-1)
        context = self.decoder(current_embedding, x, node_bias)
        state = torch.cat([context, current_embedding], dim=-1)
        slots = neighbors[batch, current_node]  # [B, k]
        slots = torch.where((slots >= 0) & (slots < n), slots, current_node.unsqueeze(-1))
        slot_keys = x[batch.unsqueeze(-1), slots]  # [B, k, d]
        return state, slot_keys


def _flatten(node_features: Tensor, node_mask: Tensor, neighbors: Tensor, neighbor_mask: Tensor,
             current_node: Tensor) -> tuple[torch.Size, tuple[Tensor, ...]]:
    if node_features.dim() < 2:
        raise ValueError(f"node_features must be [*B, N, F], got shape "
                         f"{tuple(node_features.shape)}")
    batch_shape = node_features.shape[:-2]
    n, f = node_features.shape[-2:]
    k = neighbors.shape[-1]
    expected = {
        "node_mask": (node_mask, (*batch_shape, n)),
        "neighbors": (neighbors, (*batch_shape, n, k)),
        "neighbor_mask": (neighbor_mask, (*batch_shape, n, k)),
        "current_node": (current_node, (*batch_shape, 1)),
    }
    for name, (tensor, shape) in expected.items():
        if tuple(tensor.shape) != shape:
            raise ValueError(f"{name} must have shape {shape} (from node_features "
                             f"{tuple(node_features.shape)}), got {tuple(tensor.shape)}")
    return batch_shape, (
        node_features.reshape(-1, n, f),
        node_mask.reshape(-1, n).to(torch.bool),
        neighbors.reshape(-1, n, k).to(torch.int64),
        neighbor_mask.reshape(-1, n, k).to(torch.bool),
        current_node.reshape(-1).to(torch.int64),
    )


class PointerActorNet(nn.Module):
    """Actor network: unnormalised ``logits`` ``float32 [*B, k]`` over the current node's slots.

    Example:
        >>> from rasls.models.config import ModelConfig
        >>> from rasls.models.observations import random_observation
        >>> obs = random_observation(num_nodes=30, k=6, num_features=4, batch_shape=(2,))
        >>> net = PointerActorNet(ModelConfig(embed_dim=16, num_layers=1, num_heads=2), 4)
        >>> net(*(obs[key] for key in net.in_keys)).shape
        torch.Size([2, 6])
    """

    in_keys: tuple[str, ...] = (
        "node_features", "node_mask", "neighbors", "neighbor_mask", "current_node")

    def __init__(self, config: ModelConfig, num_features: int) -> None:
        super().__init__()
        d = config.embed_dim
        self.backbone = GraphBackbone(config, num_features)
        self.query = nn.Linear(2 * d, d)
        self.key = nn.Linear(d, d)
        self.scale = 1.0 / math.sqrt(d)
        self.logit_clip = float(config.logit_clip)

    def forward(self, node_features: Tensor, node_mask: Tensor, neighbors: Tensor,
                neighbor_mask: Tensor, current_node: Tensor) -> Tensor:
        batch_shape, flat = _flatten(node_features, node_mask, neighbors, neighbor_mask,
                                     current_node)
        state, slot_keys = self.backbone(*flat)
        q = self.query(state).unsqueeze(-1)  # [B, d, 1]
        scores = torch.bmm(self.key(slot_keys), q).squeeze(-1) * self.scale  # [B, k]
        if self.logit_clip > 0:
            scores = self.logit_clip * torch.tanh(scores)
        return scores.reshape(*batch_shape, scores.shape[-1])


class QValueNet(nn.Module):
    """Critic network: ``action_value`` ``float32 [*B, k]``, one Q per slot of the current node.

    Example:
        >>> from rasls.models.config import ModelConfig
        >>> from rasls.models.observations import random_observation
        >>> obs = random_observation(num_nodes=30, k=6, num_features=4)
        >>> net = QValueNet(ModelConfig(embed_dim=16, num_layers=1, num_heads=2), 4)
        >>> net(*(obs[key] for key in net.in_keys)).shape
        torch.Size([6])
    """

    in_keys: tuple[str, ...] = PointerActorNet.in_keys

    def __init__(self, config: ModelConfig, num_features: int) -> None:
        super().__init__()
        d = config.embed_dim
        self.backbone = GraphBackbone(config, num_features)
        self.head = nn.Sequential(nn.Linear(3 * d, d), nn.ReLU(), nn.Linear(d, 1))

    def forward(self, node_features: Tensor, node_mask: Tensor, neighbors: Tensor,
                neighbor_mask: Tensor, current_node: Tensor) -> Tensor:
        batch_shape, flat = _flatten(node_features, node_mask, neighbors, neighbor_mask,
                                     current_node)
        state, slot_keys = self.backbone(*flat)
        state = state.unsqueeze(1).expand(-1, slot_keys.shape[1], -1)
        q = self.head(torch.cat([state, slot_keys], dim=-1)).squeeze(-1)  # [B, k]
        return q.reshape(*batch_shape, q.shape[-1])
