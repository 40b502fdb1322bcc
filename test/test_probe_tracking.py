"""bench/probe_tracking.py: at scale 1 it reproduces sdac-eval's figures; a scaled command
reaches the policy while the score stays on the true command; bad options are refused."""
from pathlib import Path

import numpy as np
import pytest
from bench_module import load_bench

ROOT = Path(__file__).resolve().parents[1]
POLICY = ROOT / 'policies' / 'mini_cheetah.safetensors'


@pytest.fixture(scope='module')
def probe():
    return load_bench('probe_tracking')


@pytest.fixture(scope='module')
def policy():
    from sdac_ros.agent import Policy
    return Policy.from_file(POLICY)


def test_scale_one_is_the_evaluation(probe, policy):
    from sdac_ros.training.evaluate import evaluate
    res = evaluate(lambda o: policy.act(o, deterministic=True), robot='mini_cheetah',
                   episodes=4, steps=120, seed=3, task_overrides=policy.info.get('task', {}))
    r = probe.run(policy, seed=3, episodes=4, steps=120)
    np.testing.assert_allclose(r['ret'].mean(), res.mean_return, rtol=1e-9)
    np.testing.assert_allclose(np.sqrt(np.nanmean(r['err'] ** 2)), res.rms_vx, rtol=1e-9)


def test_scaled_command_moves_the_policy_not_the_score(probe, policy):
    base = probe.run(policy, seed=3, episodes=4, steps=120)
    fast = probe.run(policy, seed=3, scale=1.5, episodes=4, steps=120)
    np.testing.assert_array_equal(fast['cmd'], base['cmd'])      # scored on the true command
    moving = np.abs(base['cmd'][:, 0]) > 0.3
    assert moving.any()
    # shown 1.5x the command, the policy goes further in the command's direction
    gain = np.sign(base['cmd'][:, 0]) * (fast['vx'][60:] - base['vx'][60:]).mean(axis=0)
    assert (gain[moving] > 0).all(), gain


def test_bad_options(probe):
    for argv in (['--scales', '0'], ['--scales', 'x'], ['--steps', '50']):
        with pytest.raises(SystemExit):
            probe.main([str(POLICY), *argv])
