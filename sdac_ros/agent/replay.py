"""Replay buffer that keeps trajectory order and the behaviour log-probability μ(a|s).

Storage is per stream (one stream = one environment copy or one remote actor): P streams ×
capacity/P steps, each a circular array in time order. A stream advances only when data for
it arrives, so remote actors may advance unevenly. Segments are read in time order and never
span a stream's write pointer (which separates the newest from the oldest data).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import torch

__all__ = ['SegmentBatch', 'ReplayBuffer', 'FIELDS']

#: stored per step: name → (trailing shape key, dtype)
FIELDS = ('obs', 'action', 'mu_logp', 'reward', 'costs', 'terminated', 'truncated', 'next_obs')


@dataclass
class SegmentBatch:
    """B contiguous segments of L steps. Shapes (B, L, ...)."""

    obs: torch.Tensor          # (B, L, obs_dim) raw observations s_t
    action: torch.Tensor       # (B, L, act_dim) a_t ∈ [−1, 1]
    mu_logp: torch.Tensor      # (B, L) log μ(a_t|s_t) of the behaviour policy
    reward: torch.Tensor       # (B, L) r_t
    costs: torch.Tensor        # (B, L, K) C_k,t
    terminated: torch.Tensor   # (B, L) bool, true failure at t
    truncated: torch.Tensor    # (B, L) bool, time-limit cut at t
    next_obs: torch.Tensor     # (B, L, obs_dim) s_{t+1} (final obs of the episode on a cut)
    stream: torch.Tensor       # (B,) int64, the stream each segment was read from

    @property
    def done(self) -> torch.Tensor:
        return self.terminated | self.truncated

    def to(self, device: torch.device | str) -> SegmentBatch:
        return SegmentBatch(**{f.name: getattr(self, f.name).to(device) for f in fields(self)})


class ReplayBuffer:
    """Per-stream circular storage of transitions (CPU tensors)."""

    def __init__(self, obs_dim: int, act_dim: int, num_costs: int, capacity: int,
                 num_streams: int = 1) -> None:
        if num_streams < 1:
            raise ValueError(f'num_streams must be >= 1, got {num_streams}')
        if capacity < num_streams:
            raise ValueError(f'replay capacity ({capacity}) must be >= num_streams '
                             f'({num_streams})')
        self.obs_dim, self.act_dim, self.num_costs = int(obs_dim), int(act_dim), int(num_costs)
        self.num_streams = int(num_streams)
        self.stream_capacity = int(capacity) // self.num_streams
        p, c = self.num_streams, self.stream_capacity
        self.shapes = {'obs': (self.obs_dim,), 'action': (self.act_dim,), 'mu_logp': (),
                       'reward': (), 'costs': (self.num_costs,), 'terminated': (),
                       'truncated': (), 'next_obs': (self.obs_dim,)}
        self.data = {k: torch.zeros((p, c) + shape, dtype=self._dtype(k))
                     for k, shape in self.shapes.items()}
        self.ptr = torch.zeros(p, dtype=torch.int64)    # next write position per stream
        self.size = torch.zeros(p, dtype=torch.int64)   # stored steps per stream

    @staticmethod
    def _dtype(key: str) -> torch.dtype:
        return torch.bool if key in ('terminated', 'truncated') else torch.float32

    def __len__(self) -> int:
        return int(self.size.sum())

    # --- writing ----------------------------------------------------------------------------
    def _as_tensor(self, key: str, value, lead: tuple[int, ...]) -> torch.Tensor:
        t = torch.as_tensor(np.asarray(value), dtype=self._dtype(key))
        want = lead + self.shapes[key]
        if tuple(t.shape) != want:
            raise ValueError(f'replay field {key!r}: expected shape {want}, got {tuple(t.shape)}')
        return t

    def add(self, stream_ids, **arrays) -> None:
        """Add one step for each of the given streams (a fleet step). Arrays (N, ...)."""
        ids = torch.as_tensor(np.asarray(stream_ids), dtype=torch.int64).reshape(-1)
        n = ids.shape[0]
        if n == 0:
            return
        if int(ids.min()) < 0 or int(ids.max()) >= self.num_streams:
            raise ValueError(f'stream ids must be in [0, {self.num_streams}), got {ids.tolist()}')
        if torch.unique(ids).shape[0] != n:
            raise ValueError('stream ids of one fleet step must be distinct')
        self._check_keys(arrays)
        pos = self.ptr[ids]
        for key in FIELDS:
            self.data[key][ids, pos] = self._as_tensor(key, arrays[key], (n,))
        self.ptr[ids] = (pos + 1) % self.stream_capacity
        self.size[ids] = torch.clamp(self.size[ids] + 1, max=self.stream_capacity)

    def add_segment(self, stream_id: int, arrays: dict, continues: bool = True) -> None:
        """Append L consecutive steps of one stream. Arrays (L, ...).

        continues=False: the chunk does not follow the stream's stored data (e.g. a remote
        actor restarted or messages were lost); the last stored step is then marked truncated
        so no trace runs across the gap (its own target still bootstraps from next_obs).
        """
        sid = int(stream_id)
        if not 0 <= sid < self.num_streams:
            raise ValueError(f'stream id must be in [0, {self.num_streams}), got {stream_id}')
        self._check_keys(arrays)
        length = np.asarray(arrays['reward']).shape[0] if np.ndim(arrays['reward']) else 0
        chunk = {k: self._as_tensor(k, arrays[k], (length,)) for k in FIELDS}
        if length == 0:
            return
        cap = self.stream_capacity
        if not continues and int(self.size[sid]) > 0:
            last = (int(self.ptr[sid]) - 1) % cap
            self.data['truncated'][sid, last] |= ~self.data['terminated'][sid, last]
        if length > cap:                              # keep the newest `cap` steps
            chunk = {k: v[-cap:] for k, v in chunk.items()}
            length = cap
        pos = (int(self.ptr[sid]) + torch.arange(length)) % cap
        for key in FIELDS:
            self.data[key][sid, pos] = chunk[key]
        self.ptr[sid] = (int(self.ptr[sid]) + length) % cap
        self.size[sid] = min(int(self.size[sid]) + length, cap)

    @staticmethod
    def _check_keys(arrays: dict) -> None:
        missing = [k for k in FIELDS if k not in arrays]
        extra = [k for k in arrays if k not in FIELDS]
        if missing or extra:
            raise ValueError(f'replay arrays: missing {missing}, unknown {extra}; '
                             f'expected {list(FIELDS)}')

    # --- reading ----------------------------------------------------------------------------
    def can_sample(self, segment_length: int) -> bool:
        return bool((self.size >= segment_length).any())

    def sample_segments(self, n_segments: int, segment_length: int, n_latest: int = 0,
                        generator: torch.Generator | None = None) -> SegmentBatch:
        """B = n_segments segments of L steps: the `n_latest` newest chunks + random ones.

        The newest chunks are taken round-robin over the streams, newest first (stream s's
        j-th chunk ends j·L steps before its write pointer). Random segments start uniformly
        over all valid (stream, start) pairs. Returns CPU tensors (B, L, ...).
        """
        length = int(segment_length)
        if not self.can_sample(length):
            raise ValueError(f'replay holds no stream with {length} steps yet '
                             f'(sizes {self.size.tolist()})')
        if not 0 <= n_latest <= n_segments:
            raise ValueError(f'n_latest must be in [0, n_segments], got {n_latest}')
        streams: list[int] = []
        offsets: list[int] = []                        # logical offset from the oldest step
        # newest chunks, round-robin over streams
        chunk = [0] * self.num_streams
        sizes = self.size.tolist()
        while len(streams) < n_latest:
            progressed = False
            for s in range(self.num_streams):
                if len(streams) >= n_latest:
                    break
                off = sizes[s] - length * (chunk[s] + 1)
                if off >= 0:
                    streams.append(s)
                    offsets.append(off)
                    chunk[s] += 1
                    progressed = True
            if not progressed:                         # not enough data: fill at random
                break
        # random segments over all valid starts
        n_rand = n_segments - len(streams)
        if n_rand > 0:
            valid = torch.clamp(self.size - length + 1, min=0)          # starts per stream
            cum = torch.cumsum(valid, 0)
            draw = torch.randint(int(cum[-1]), (n_rand,), generator=generator)
            s_idx = torch.searchsorted(cum, draw, right=True)
            start = draw - (cum[s_idx] - valid[s_idx])
            streams += s_idx.tolist()
            offsets += start.tolist()
        s_t = torch.as_tensor(streams, dtype=torch.int64)
        o_t = torch.as_tensor(offsets, dtype=torch.int64)
        # physical index: oldest = ptr − size (mod cap), then the offset, then time
        base = (self.ptr[s_t] - self.size[s_t] + o_t) % self.stream_capacity
        t_idx = (base[:, None] + torch.arange(length)[None, :]) % self.stream_capacity
        s_idx2 = s_t[:, None].expand_as(t_idx)
        return SegmentBatch(**{k: self.data[k][s_idx2, t_idx] for k in FIELDS}, stream=s_t)

    def sample_transitions(self, n: int, keys: tuple[str, ...] = ('obs', 'action', 'mu_logp'),
                           generator: torch.Generator | None = None,
                           newest: int | None = None,
                           streams: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """n transitions drawn independently and uniformly (with replacement) over the stored
        steps of every stream — all of them, or only each stream's `newest` steps — or, with
        `streams` (bool (num_streams,)), of the marked streams only; returns CPU tensors
        {key: (n, ...)}."""
        n = int(n)
        if n < 1:
            raise ValueError(f'sample_transitions: n must be >= 1, got {n}')
        if newest is not None and int(newest) < 1:
            raise ValueError(f'sample_transitions: newest must be None or >= 1, got {newest}')
        unknown = [k for k in keys if k not in self.data]
        if unknown:
            raise ValueError(f'sample_transitions: unknown keys {unknown}; expected {list(FIELDS)}')
        used = self.size if newest is None else torch.clamp(self.size, max=int(newest))
        if streams is not None:
            streams = torch.as_tensor(streams)
            if streams.dtype != torch.bool or streams.shape != (self.num_streams,):
                raise ValueError(f'sample_transitions: streams must be a bool mask of shape '
                                 f'({self.num_streams},), got {streams.dtype} '
                                 f'{tuple(streams.shape)}')
            used = torch.where(streams, used, torch.zeros_like(used))
        cum = torch.cumsum(used, 0)
        total = int(cum[-1])
        if total == 0:
            raise ValueError('sample_transitions: the replay is empty'
                             + (' in the selected streams' if streams is not None else ''))
        draw = torch.randint(total, (n,), generator=generator)
        s_idx = torch.searchsorted(cum, draw, right=True)
        # cum − draw ∈ [1, used]: steps back from the stream's newest; offset from its oldest
        offset = self.size[s_idx] - (cum[s_idx] - draw)
        t_idx = (self.ptr[s_idx] - self.size[s_idx] + offset) % self.stream_capacity
        return {k: self.data[k][s_idx, t_idx] for k in keys}

    # --- persistence ------------------------------------------------------------------------
    def state_tensors(self, prefix: str) -> dict[str, torch.Tensor]:
        out = {f'{prefix}{k}': v for k, v in self.data.items()}
        out[f'{prefix}ptr'] = self.ptr.clone()
        out[f'{prefix}size'] = self.size.clone()
        return out

    def load_state_tensors(self, tensors: dict[str, torch.Tensor], prefix: str) -> None:
        for key in list(self.data) + ['ptr', 'size']:
            name = f'{prefix}{key}'
            if name not in tensors:
                raise KeyError(f'checkpoint lacks replay tensor {name!r}')
            ref = self.data[key] if key in self.data else self.ptr
            t = tensors[name]
            if tuple(t.shape) != tuple(ref.shape) or t.dtype != ref.dtype:
                raise ValueError(f'replay tensor {name!r}: expected {tuple(ref.shape)} '
                                 f'{ref.dtype}, got {tuple(t.shape)} {t.dtype}')
        for key in self.data:
            self.data[key] = tensors[f'{prefix}{key}'].clone()
        self.ptr = tensors[f'{prefix}ptr'].clone()
        self.size = tensors[f'{prefix}size'].clone()
