"""Inference-only policy: the actor + the observation normaliser, no critics, no replay.

Built from `SDAC.export_policy()` tensors, a safetensors file, or safetensors bytes (the
payload of the ROS weights message). The architecture (obs_dim, act_dim, hidden sizes) is
read from the weight shapes and cross-checked against the blob's metadata.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import torch

from sdac_ros.agent import checkpoint as ckpt
from sdac_ros.agent.networks import Actor
from sdac_ros.agent.normalizer import RunningNormalizer

__all__ = ['Policy']

_TRUNK = re.compile(r'^actor\.trunk\.(\d+)\.weight$')


def _architecture(tensors: dict[str, torch.Tensor]) -> dict[str, Any]:
    """obs_dim, act_dim, hidden from the actor weight shapes; ValueError when inconsistent."""
    for key in ('actor.head.weight', 'actor.head.bias', 'obs_norm.mean', 'obs_norm.std'):
        if key not in tensors:
            raise ValueError(f'policy weights lack tensor {key!r}')
    layers = sorted(int(m.group(1)) for k in tensors if (m := _TRUNK.match(k)))
    if not layers:
        raise ValueError('policy weights have no actor.trunk layers')
    hidden, width = [], None
    for i in layers:
        w = tensors[f'actor.trunk.{i}.weight']
        if w.dim() != 2:
            raise ValueError(f'actor.trunk.{i}.weight must be 2-D, got {tuple(w.shape)}')
        if width is not None and w.shape[1] != width:
            raise ValueError(f'actor.trunk.{i}.weight has {w.shape[1]} inputs, expected {width}')
        width = w.shape[0]
        hidden.append(int(w.shape[0]))
    obs_dim = int(tensors[f'actor.trunk.{layers[0]}.weight'].shape[1])
    head = tensors['actor.head.weight']
    if head.dim() != 2 or head.shape[1] != width or head.shape[0] % 2:
        raise ValueError(f'actor.head.weight has shape {tuple(head.shape)}, expected '
                         f'(2·act_dim, {width})')
    return {'obs_dim': obs_dim, 'act_dim': int(head.shape[0] // 2), 'hidden': hidden}


def _info_of(meta: dict[str, Any]) -> dict[str, Any]:
    """The `info` of a policy blob; for an agent checkpoint written by the trainer, the robot
    and task settings of its training run."""
    if meta.get('kind') == 'sdac_policy':
        info = meta.get('info', {})
        return dict(info) if isinstance(info, dict) else {}
    try:
        train = json.loads(meta.get('trainer', '{}')).get('train_config', {})
    except (TypeError, ValueError):
        return {}
    return {k: train[k] for k in ('robot', 'task', 'preset', 'seed') if k in train}


def _policy_tensors_from_agent(tensors: dict[str, torch.Tensor], meta: dict[str, Any],
                               origin: str) -> dict[str, torch.Tensor]:
    """The inference tensors of an SDAC agent checkpoint (same as SDAC.export_policy)."""
    try:
        cfg = meta['config']
        out = {k: v for k, v in tensors.items() if k.startswith('actor.')}
        # the agent's own normaliser state, so σ is RunningNormalizer.std (eps, floor)
        norm = RunningNormalizer(tensors['obs_norm.mean'].numel(),
                                 min_std=float(cfg.get('obs_norm_min_std', 0.0)))
        norm.load_state_tensors(tensors, 'obs_norm.')
        normalize = bool(cfg['obs_normalize'])
        out['obs_norm.mean'] = torch.as_tensor(norm.mean, dtype=torch.float32)
        out['obs_norm.std'] = torch.as_tensor(norm.std, dtype=torch.float32)
        out['obs_norm.clip'] = torch.tensor([float(cfg['obs_clip']) if normalize else math.inf])
        out['obs_norm.enabled'] = torch.tensor([1 if normalize else 0])
        out['policy.log_std_bounds'] = torch.tensor([float(cfg['log_std_min']),
                                                     float(cfg['log_std_max'])])
    except KeyError as exc:
        raise ValueError(f'{origin}: agent checkpoint lacks {exc}') from None
    return out


class Policy:
    """π(a|s) for deployment: a = tanh(μ(normalise(s))) (deterministic) or a sample."""

    def __init__(self, tensors: dict[str, torch.Tensor], info: dict[str, Any] | None = None
                 ) -> None:
        #: free-form facts carried with the weights (robot, task settings, training facts)
        self.info: dict[str, Any] = dict(info or {})
        arch = _architecture(tensors)
        self.obs_dim, self.act_dim = arch['obs_dim'], arch['act_dim']
        self.hidden = tuple(arch['hidden'])
        bounds = tensors.get('policy.log_std_bounds', torch.tensor([-20.0, 2.0]))
        self.actor = Actor(self.obs_dim, self.act_dim, self.hidden, float(bounds[0]),
                           float(bounds[1]))
        self._load_into(tensors)
        self.actor.eval()
        self.actor.requires_grad_(False)

    # --- weights ------------------------------------------------------------------------------
    def _load_into(self, tensors: dict[str, torch.Tensor]) -> None:
        arch = _architecture(tensors)
        mine = {'obs_dim': self.obs_dim, 'act_dim': self.act_dim, 'hidden': list(self.hidden)}
        if arch != mine:
            raise ValueError(f'policy weights do not match the network: weights {arch}, '
                             f'network {mine}')
        own = self.actor.state_dict()
        missing = [k for k in own if f'actor.{k}' not in tensors]
        if missing:
            raise ValueError(f'policy weights lack tensors {["actor." + k for k in missing]}')
        for k, ref in own.items():
            t = tensors[f'actor.{k}']
            if tuple(t.shape) != tuple(ref.shape):
                raise ValueError(f'actor.{k}: expected shape {tuple(ref.shape)}, got '
                                 f'{tuple(t.shape)}')
            if not bool(torch.isfinite(t).all()):
                raise ValueError(f'actor.{k} contains NaN/inf')
        for key in ('obs_norm.mean', 'obs_norm.std'):
            if tuple(tensors[key].shape) != (self.obs_dim,):
                raise ValueError(f'{key}: expected shape ({self.obs_dim},), got '
                                 f'{tuple(tensors[key].shape)}')
        std = tensors['obs_norm.std'].float()
        if not bool(torch.isfinite(std).all()) or bool((std <= 0).any()):
            raise ValueError('obs_norm.std must be finite and > 0')
        self.actor.load_state_dict({k: tensors[f'actor.{k}'].float() for k in own})
        self.obs_mean = tensors['obs_norm.mean'].float().clone()
        self.obs_std = std.clone()
        self.obs_clip = float(tensors.get('obs_norm.clip', torch.tensor([math.inf]))[0])
        self.normalize_obs = bool(int(tensors.get('obs_norm.enabled', torch.tensor([1]))[0]))

    def load_tensors(self, tensors: dict[str, torch.Tensor]) -> None:
        """Replace the weights live (same architecture, else ValueError)."""
        self._load_into(tensors)

    def load_bytes(self, data: bytes) -> None:
        """Replace the weights from a `to_bytes` blob (same architecture, else ValueError)."""
        tensors, meta = self._unpack(data)
        self._load_into(tensors)

    def tensors(self) -> dict[str, torch.Tensor]:
        out = {f'actor.{k}': v.detach().clone() for k, v in self.actor.state_dict().items()}
        out['obs_norm.mean'] = self.obs_mean.clone()
        out['obs_norm.std'] = self.obs_std.clone()
        out['obs_norm.clip'] = torch.tensor([self.obs_clip])
        out['obs_norm.enabled'] = torch.tensor([1 if self.normalize_obs else 0])
        out['policy.log_std_bounds'] = torch.tensor([self.actor.log_std_min,
                                                     self.actor.log_std_max])
        return out

    @property
    def metadata(self) -> dict[str, Any]:
        return {'kind': 'sdac_policy', 'obs_dim': self.obs_dim, 'act_dim': self.act_dim,
                'hidden': list(self.hidden), 'info': self.info}

    # --- (de)serialisation --------------------------------------------------------------------
    @classmethod
    def from_tensors(cls, tensors: dict[str, torch.Tensor],
                     info: dict[str, Any] | None = None) -> Policy:
        return cls(tensors, info)

    def to_bytes(self) -> bytes:
        """safetensors bytes (with metadata) for files and the ROS weights message."""
        return ckpt.pack(self.tensors(), self.metadata)

    @staticmethod
    def _unpack(data: bytes, origin: str = '<policy bytes>') -> tuple[dict, dict]:
        """Policy tensors from a policy blob, or from a full agent checkpoint (its actor and
        normaliser)."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise ValueError(f'policy weights must be bytes, got {type(data).__name__}')
        tensors, meta = ckpt.unpack(bytes(data), origin)
        if meta.get('kind') == 'sdac_agent':
            return _policy_tensors_from_agent(tensors, meta, origin), meta
        if meta.get('kind') != 'sdac_policy':
            raise ValueError(f'{origin}: not an SDAC policy blob (kind {meta.get("kind")!r})')
        arch = _architecture(tensors)
        declared = {k: meta.get(k) for k in ('obs_dim', 'act_dim', 'hidden')}
        if declared != arch:
            raise ValueError(f'{origin}: metadata {declared} does not match the weights {arch}')
        return tensors, meta

    @classmethod
    def from_bytes(cls, data: bytes) -> Policy:
        tensors, meta = cls._unpack(data)
        return cls(tensors, _info_of(meta))

    def save(self, path: str | Path) -> None:
        ckpt.atomic_write_bytes(path, self.to_bytes())

    @classmethod
    def from_file(cls, path: str | Path) -> Policy:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f'policy file not found: {path}')
        tensors, meta = cls._unpack(path.read_bytes(), str(path))
        return cls(tensors, _info_of(meta))

    # --- inference ----------------------------------------------------------------------------
    def act(self, obs: Any, deterministic: bool = True,
            generator: torch.Generator | None = None) -> np.ndarray:
        """Actions in [−1, 1]: obs (N, obs_dim) → (N, A), or (obs_dim,) → (A,)."""
        arr = np.asarray(obs, dtype=np.float32)
        single = arr.ndim == 1
        if single:
            arr = arr[None]
        if arr.ndim != 2 or arr.shape[1] != self.obs_dim:
            raise ValueError(f'obs: expected shape (N, {self.obs_dim}) or ({self.obs_dim},), '
                             f'got {np.asarray(obs).shape}')
        if not np.all(np.isfinite(arr)):
            raise ValueError('obs contains NaN/inf')
        with torch.no_grad():
            x = torch.from_numpy(arr)
            if self.normalize_obs:
                x = ((x - self.obs_mean) / self.obs_std).clamp(-self.obs_clip, self.obs_clip)
            mean, log_std = self.actor.dist_params(x)
            if deterministic:
                a = torch.tanh(mean)
            else:
                noise = torch.randn(mean.shape, generator=generator)
                a = torch.tanh(mean + noise * torch.exp(log_std))
        out = a.numpy()
        return out[0] if single else out
