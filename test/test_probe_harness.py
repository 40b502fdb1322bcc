"""bench/probe_harness.py: falls, blow-ups and harness torques per cap."""
import numpy as np
import pytest
from bench_module import load_bench


@pytest.fixture(scope='module')
def probe():
    return load_bench('probe_harness')


@pytest.fixture(scope='module')
def policy():
    from sdac_ros.agent import SDAC, Policy, SDACConfig
    from sdac_ros.task import LocomotionEnv
    env = LocomotionEnv('mini_cheetah', num_envs=1, seed=0)
    obs_dim, act_dim = env.obs_dim, env.act_dim
    env.close()
    cfg = SDACConfig(actor_hidden=(16, 16), critic_hidden=(16, 16), init_log_std=-1.0)
    return Policy.from_tensors(SDAC(obs_dim, act_dim, 3, cfg, device='cpu').export_policy())


def test_cap_bounds_the_torque(probe, policy):
    """A stiff spring on a noisy random policy: uncapped |τ| exceeds 5 N m, capped it never
    does; the counts are consistent and the statistics ordered."""
    task = {'episode_length': 50, 'assist_gains': (400.0, 40.0)}
    free = probe.harness_rollout(policy, 'mini_cheetah', task, 0.0, 4, 40, 3)
    capped = probe.harness_rollout(policy, 'mini_cheetah', task, 5.0, 4, 40, 3)
    assert free['max'] > 5.0
    assert capped['max'] <= 5.0 + 1e-9
    for r in (free, capped):
        assert 0 <= r['blow_ups'] <= r['falls']
        assert r['p50'] <= r['p99'] <= r['p999'] <= r['max']
        assert 0.0 <= r['tilt'] <= 1.0


def test_no_harness_raises(probe, policy):
    with pytest.raises(ValueError, match='no harness'):
        probe.harness_rollout(policy, 'mini_cheetah', {'episode_length': 50}, 0.0, 2, 5, 0)


def test_main_prints_a_row_per_cap(probe, policy, tmp_path, capsys):
    policy.save(tmp_path / 'p.safetensors')
    cfg = tmp_path / 'run.yaml'
    cfg.write_text('robot: mini_cheetah\ntask:\n  episode_length: 50\n'
                   '  assist_gains: [100.0, 10.0]\n')
    assert probe.main([str(tmp_path / 'p.safetensors'), str(cfg), '--caps', '0,20',
                       '--robots', '2', '--steps', '10']) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith('| ')]
    assert [r.split('|')[1].strip() for r in rows[1:]] == ['0', '20']
    assert np.isfinite(float(rows[1].split('|')[4]))
