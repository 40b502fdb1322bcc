"""Training loop, evaluation, export (used by train_node and the command-line tools)."""
from sdac_ros.training.config import TrainConfig
from sdac_ros.training.trainer import Trainer, build_sdac_config

__all__ = ['TrainConfig', 'Trainer', 'build_sdac_config', 'format_progress']


def format_progress(row: dict) -> str:
    """One terminal line per episode round: steps, reward, cost rates vs limits, time left."""
    costs = ' '.join(
        f"{name}={row.get('cost_' + name, float('nan')):.3f}/{lim:.3f}"
        + ('!' if row.get('cost_' + name, 0.0) > lim else '')
        for name, lim in zip(row.get('cost_names', []), row.get('cost_limits', [])))
    left = row.get('time_left', float('nan'))
    left_s = '?' if left != left else f'{left / 60:.0f} min'
    line = (f"steps {row['steps']:>9,d}  upd {row['updates']:>5d}  "
            f"r/step {row['reward_per_step']:+.3f}  costs {costs}  "
            f"fall {row['fall_rate']:.2f}  t {row['time'] / 60:.1f} min  left {left_s}")
    ev = row.get('eval')
    if ev:
        line += (f"\n  eval: return {ev['mean_return']:.1f}  rms_vx {ev['rms_vx']:.3f}  "
                 f"costs {['%.3f' % c for c in ev['cost_rates']]}  fall {ev['fall_rate']:.2f}  "
                 f"limits {'MET' if ev['limits_met'] else 'violated'}")
    return line
