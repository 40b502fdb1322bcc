"""Running observation normaliser (batched Welford / Chan's parallel update), float64 state."""
from __future__ import annotations

import math

import numpy as np
import torch

__all__ = ['RunningNormalizer']


class RunningNormalizer:
    """x_n = clip((x − mean)/σ, ±clip), σ = max(sqrt(var + eps), min_std), with running
    mean/var over all samples.

    Args:
        dim: feature dimension D.
        clip: clip of the normalised values.
        freeze_after: stop updating after this many samples (None: never).
        enabled: False → identity (still validates shapes).
        eps: added to the variance.
        min_std: floor on σ, in the features' own units (0 = none). A feature that barely
            varies in training (Cassie's hip roll angle: std 0.006 rad) would otherwise be
            scaled up ~100×, so a small deviation of it saturates the network's input.
    """

    def __init__(self, dim: int, clip: float = 10.0, freeze_after: int | None = None,
                 enabled: bool = True, eps: float = 1e-8,
                 min_std: float = 0.0) -> None:
        if not (math.isfinite(min_std) and min_std >= 0.0):
            raise ValueError(f'min_std must be finite and >= 0, got {min_std!r}')
        self.dim = int(dim)
        self.clip = float(clip)
        self.freeze_after = freeze_after
        self.enabled = bool(enabled)
        self.eps = float(eps)
        self.min_std = float(min_std)
        self.count = 0
        self.mean = np.zeros(self.dim)       # (D,) running mean
        self.m2 = np.zeros(self.dim)         # (D,) sum of squared deviations

    @property
    def frozen(self) -> bool:
        return self.freeze_after is not None and self.count >= self.freeze_after

    @property
    def var(self) -> np.ndarray:
        """(D,) population variance (1 before any sample)."""
        if self.count == 0:
            return np.ones(self.dim)
        return self.m2 / self.count

    @property
    def std(self) -> np.ndarray:
        return np.maximum(np.sqrt(self.var + self.eps), self.min_std)

    def update(self, x: np.ndarray) -> None:
        """Add a batch (N, D) of samples (Chan et al. parallel combination)."""
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise ValueError(f'normaliser expects (N, {self.dim}), got {x.shape}')
        if not self.enabled or self.frozen or x.shape[0] == 0:
            return
        if self.freeze_after is not None:
            x = x[: self.freeze_after - self.count]
        n_b = x.shape[0]
        mean_b = x.mean(0)
        m2_b = ((x - mean_b) ** 2).sum(0)
        n_a, n = self.count, self.count + n_b
        delta = mean_b - self.mean
        # combined mean and M2 of two sample sets
        self.mean = self.mean + delta * (n_b / n)
        self.m2 = self.m2 + m2_b + delta ** 2 * (n_a * n_b / n)
        self.count = n

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        """Normalise a tensor (…, D) with the current statistics (no update)."""
        if not self.enabled:
            return x
        mean = torch.as_tensor(self.mean, dtype=x.dtype, device=x.device)
        std = torch.as_tensor(self.std, dtype=x.dtype, device=x.device)
        return ((x - mean) / std).clamp(-self.clip, self.clip)

    # --- persistence ------------------------------------------------------------------------
    def state_tensors(self, prefix: str) -> dict[str, torch.Tensor]:
        return {f'{prefix}mean': torch.from_numpy(self.mean.copy()),
                f'{prefix}m2': torch.from_numpy(self.m2.copy()),
                f'{prefix}count': torch.tensor([self.count], dtype=torch.int64)}

    def load_state_tensors(self, tensors: dict[str, torch.Tensor], prefix: str) -> None:
        for key in ('mean', 'm2'):
            t = tensors[f'{prefix}{key}']
            if tuple(t.shape) != (self.dim,):
                raise ValueError(f'normaliser {key}: expected shape ({self.dim},), '
                                 f'got {tuple(t.shape)}')
        self.mean = tensors[f'{prefix}mean'].double().numpy().copy()
        self.m2 = tensors[f'{prefix}m2'].double().numpy().copy()
        self.count = int(tensors[f'{prefix}count'].reshape(-1)[0])
