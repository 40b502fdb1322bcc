"""Safetensors files written atomically, with a content hash and JSON metadata; no pickle.

A file holds named tensors plus one metadata entry 'sdac' (a JSON document) and 'sha256'
(a hash over every tensor's name, dtype, shape and bytes), so a damaged file is detected
even where the safetensors container itself still parses.
Optimiser states are flattened into named tensors; their non-tensor values go to the JSON.
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load as st_load
from safetensors.torch import save as st_save

__all__ = ['atomic_write_bytes', 'pack', 'unpack', 'save_file', 'load_file',
           'flatten_optimizer', 'unflatten_optimizer', 'CheckpointError']

FORMAT = 'sdac_ros/1'


class CheckpointError(ValueError):
    """A checkpoint that cannot be read: corrupt, truncated or not ours."""


def _digest(tensors: dict[str, torch.Tensor]) -> str:
    h = hashlib.sha256()
    for name in sorted(tensors):
        t = tensors[name].detach().cpu().contiguous()
        h.update(f'{name}|{t.dtype}|{tuple(t.shape)}|'.encode())
        if t.numel():
            h.update(t.reshape(-1).view(torch.uint8).numpy())
    return h.hexdigest()


def pack(tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> bytes:
    """Serialise tensors (moved to CPU, contiguous, unshared) + JSON metadata to bytes."""
    clean = {k: v.detach().cpu().contiguous().clone() for k, v in tensors.items()}
    metadata = {'format': FORMAT, 'sdac': json.dumps(meta, sort_keys=True),
                'sha256': _digest(clean)}
    return st_save(clean, metadata=metadata)


def _read_header(data: bytes, origin: str) -> dict[str, str]:
    if len(data) < 8:
        raise CheckpointError(f'{origin}: not a safetensors file (only {len(data)} bytes)')
    n = int.from_bytes(data[:8], 'little')
    if n <= 0 or 8 + n > len(data):
        raise CheckpointError(f'{origin}: truncated or corrupt safetensors header '
                              f'(header {n} bytes, file {len(data)} bytes)')
    try:
        header = json.loads(data[8:8 + n].decode('utf-8'))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f'{origin}: corrupt safetensors header ({exc})') from None
    meta = header.get('__metadata__') or {}
    if not isinstance(meta, dict):
        raise CheckpointError(f'{origin}: corrupt metadata')
    return meta


def unpack(data: bytes,
           origin: str = '<bytes>') -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Parse and verify bytes from `pack`; CheckpointError on any damage."""
    meta = _read_header(data, origin)
    if meta.get('format') != FORMAT:
        raise CheckpointError(f'{origin}: not an sdac_ros file (format {meta.get("format")!r}, '
                              f'expected {FORMAT!r})')
    try:
        tensors = st_load(bytes(data))
    except (SafetensorError, RuntimeError, ValueError) as exc:
        raise CheckpointError(f'{origin}: corrupt or truncated safetensors data ({exc})') from None
    if _digest(tensors) != meta.get('sha256'):
        raise CheckpointError(f'{origin}: content hash mismatch (file damaged)')
    try:
        doc = json.loads(meta['sdac'])
    except (KeyError, json.JSONDecodeError) as exc:
        raise CheckpointError(f'{origin}: corrupt metadata document ({exc})') from None
    return tensors, doc


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write to a temporary file in the same directory, fsync, then os.replace."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f'.{path.name}.', suffix='.tmp', dir=path.parent)
    try:
        # mkstemp creates 0600; give the file the usual permissions (0666 less the umask)
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, 'wb') as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    try:                                  # make the rename itself durable
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def save_file(path: str | Path, tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> None:
    atomic_write_bytes(path, pack(tensors, meta))


def load_file(path: str | Path) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f'checkpoint not found: {path}')
    return unpack(path.read_bytes(), str(path))


# --- optimisers ---------------------------------------------------------------------------
def flatten_optimizer(opt: torch.optim.Optimizer, prefix: str
                      ) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Optimizer state → named tensors `{prefix}{param}.{key}` + JSON-able rest."""
    sd = opt.state_dict()
    tensors: dict[str, torch.Tensor] = {}
    scalars: dict[str, dict[str, Any]] = {}
    for pid, state in sd['state'].items():
        for key, value in state.items():
            if torch.is_tensor(value):
                tensors[f'{prefix}{pid}.{key}'] = value
            else:
                scalars.setdefault(str(pid), {})[key] = value
    meta = {'param_groups': sd['param_groups'], 'scalars': scalars,
            'tensor_keys': sorted(tensors)}
    return tensors, meta


def unflatten_optimizer(opt: torch.optim.Optimizer, tensors: dict[str, torch.Tensor],
                        meta: dict[str, Any], prefix: str) -> None:
    """Inverse of `flatten_optimizer`; ValueError when the state does not fit `opt`."""
    state: dict[int, dict[str, Any]] = {}
    for name in meta['tensor_keys']:
        if name not in tensors:
            raise CheckpointError(f'checkpoint lacks optimiser tensor {name!r}')
        pid, key = name[len(prefix):].split('.', 1)
        state.setdefault(int(pid), {})[key] = tensors[name]
    for pid, values in meta['scalars'].items():
        state.setdefault(int(pid), {}).update(values)
    params = [p for g in opt.param_groups for p in g['params']]
    for pid, values in state.items():
        if pid >= len(params):
            raise ValueError(f'optimiser state for parameter {pid}, but only {len(params)}')
        for key, value in values.items():
            if torch.is_tensor(value) and value.dim() > 0 and value.shape != params[pid].shape:
                raise ValueError(f'optimiser state {prefix}{pid}.{key}: expected shape '
                                 f'{tuple(params[pid].shape)}, got {tuple(value.shape)}')
    groups = meta['param_groups']
    if len(groups) != len(opt.param_groups) or any(
            len(g['params']) != len(h['params']) for g, h in zip(groups, opt.param_groups)):
        raise ValueError('optimiser parameter groups do not match the checkpoint')
    opt.load_state_dict({'state': state, 'param_groups': groups})
