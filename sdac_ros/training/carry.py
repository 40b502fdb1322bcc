"""`sdac-carry`: a training run's state, small enough to commit, to go on in a later session.

A run's checkpoint holds its replay (≈ 100 MB for 100 k steps) so that a resume is exact.
Runs longer than a session outlive the machine only through the repository, so this writes
`OUT/checkpoint.safetensors` without the replay (networks, optimisers, normaliser, RNG,
counters and trainer state: ≈ 10 MB for the fast preset), next to the run's `progress.csv`,
`eval.csv`, `best_policy.safetensors` and `candidates/`. A later session goes on with

    sdac-train <the run's own options> --run-dir runs/NAME --init-from carry/NAME

which warm-starts from it (the replay refills in the first episode round; the rest of the
run continues as it was, so the learning curve is one curve). Not an exact resume: the
first updates see only new data.
"""
from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from sdac_ros.agent import checkpoint
from sdac_ros.training.errors import cli_errors

__all__ = ['carry', 'main']

#: files of a run directory copied alongside the carried checkpoint
_FILES = ('progress.csv', 'eval.csv', 'best_policy.safetensors')


def carry(run_dir: str | Path, out_dir: str | Path) -> Path:
    """Write `out_dir/checkpoint.safetensors` (the run's checkpoint less its replay) and copy
    the run's logs and kept policies; returns the checkpoint path."""
    run_dir, out_dir = Path(run_dir), Path(out_dir)
    src = run_dir / 'checkpoint.safetensors'
    if not src.is_file():
        raise FileNotFoundError(f'no checkpoint at {src}')
    if out_dir.resolve() == run_dir.resolve():
        raise ValueError('the output directory must differ from the run directory')
    tensors, meta = checkpoint.load_file(src)
    if meta.get('kind') != 'sdac_agent' or 'trainer' not in meta:
        raise checkpoint.CheckpointError(f'{src}: not a training-run checkpoint')
    tensors = {k: v for k, v in tensors.items() if not k.startswith('replay.')}
    meta = {**meta, 'include_replay': False}
    out_dir.mkdir(parents=True, exist_ok=True)
    dst = out_dir / 'checkpoint.safetensors'
    checkpoint.save_file(dst, tensors, meta)            # atomic
    for name in _FILES:
        if (run_dir / name).is_file():
            shutil.copyfile(run_dir / name, out_dir / name)
    if (run_dir / 'candidates').is_dir():
        shutil.rmtree(out_dir / 'candidates', ignore_errors=True)
        shutil.copytree(run_dir / 'candidates', out_dir / 'candidates')
    return dst


@cli_errors('sdac-carry')
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog='sdac-carry', description=__doc__.splitlines()[0])
    p.add_argument('run_dir', help='a training run directory (with checkpoint.safetensors)')
    p.add_argument('--out', default=None,
                   help='output directory (default: carry/<the run directory\'s name>)')
    args = p.parse_args(argv)
    out = Path(args.out) if args.out else Path('carry') / Path(args.run_dir).resolve().name
    dst = carry(args.run_dir, out)
    print(f'sdac-carry: {dst} ({dst.stat().st_size / 1e6:.1f} MB); go on with '
          f'`sdac-train <the run\'s options> --run-dir {args.run_dir} --init-from {out}`')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
