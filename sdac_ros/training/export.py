"""`sdac-export`: a trained actor as TorchScript (and ONNX where the `onnx` package is
installed) for deployment outside Python.

The exported graph is the deterministic policy: a = tanh(μ_ψ(clip((s − mean)/std, ±clip))),
observations (N, obs_dim) float32 → actions (N, act_dim) in [−1, 1]. The observation it
expects and what becomes of its action (filter, q_ref, joint limits; for a policy trained
with `task.mirror`, the left/right mirror maps) are those of
`sdac_ros.task.LocomotionController` with the task settings in the policy's metadata, which
`main` prints.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import torch
from torch import nn

from sdac_ros.training.errors import cli_errors

__all__ = ['DeterministicActor', 'export_torchscript', 'export_onnx', 'main']


class DeterministicActor(nn.Module):
    """Normaliser + actor mean + tanh as one module (the policy's deterministic action)."""

    def __init__(self, policy) -> None:
        super().__init__()
        self.trunk = policy.actor.trunk
        self.head = policy.actor.head
        self.act_dim = int(policy.act_dim)
        enabled = bool(policy.normalize_obs)
        self.register_buffer('obs_mean', policy.obs_mean.clone() if enabled
                             else torch.zeros(policy.obs_dim))
        self.register_buffer('obs_std', policy.obs_std.clone() if enabled
                             else torch.ones(policy.obs_dim))
        self.clip = float(policy.obs_clip) if enabled else 1e30

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        x = ((obs - self.obs_mean) / self.obs_std).clamp(-self.clip, self.clip)
        out = self.head(self.trunk(x))
        return torch.tanh(out[:, : self.act_dim])          # mean of the pre-tanh Gaussian


def export_torchscript(policy, path: Path) -> Path:
    module = torch.jit.script(DeterministicActor(policy).eval())
    path.parent.mkdir(parents=True, exist_ok=True)
    module.save(str(path))
    return path


def export_onnx(policy, path: Path) -> Path:
    if importlib.util.find_spec('onnx') is None:
        raise RuntimeError('ONNX export needs the onnx package: pip install onnx')
    module = DeterministicActor(policy).eval()
    dummy = torch.zeros(1, policy.obs_dim)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.onnx.export(module, (dummy,), str(path), input_names=['obs'], output_names=['action'],
                      dynamic_axes={'obs': {0: 'batch'}, 'action': {0: 'batch'}},
                      dynamo=False)
    return path


@cli_errors('sdac-export')
def main(argv: list[str] | None = None) -> int:
    from sdac_ros.agent import Policy

    p = argparse.ArgumentParser(prog='sdac-export', description=__doc__.splitlines()[0])
    p.add_argument('--policy', required=True, help='policy .safetensors')
    p.add_argument('--out', default='build/export', help='output folder')
    p.add_argument('--no-onnx', action='store_true')
    args = p.parse_args(argv)
    policy = Policy.from_file(args.policy)
    stem = Path(args.policy).stem
    out = Path(args.out)
    task = policy.info.get('task', {}) if isinstance(policy.info, dict) else {}
    print('task settings (build the observation with LocomotionController and these):',
          task or '{} (the defaults)')
    if task.get('mirror'):
        print('note: trained with task.mirror - while sin(phase of leg 0) < 0 the observation '
              'is the mirror image and the action is mapped back (LocomotionController)')
    print('torchscript:', export_torchscript(policy, out / f'{stem}.pt'))
    if not args.no_onnx:
        try:
            print('onnx:', export_onnx(policy, out / f'{stem}.onnx'))
        except RuntimeError as exc:
            print(f'onnx: skipped ({exc})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
