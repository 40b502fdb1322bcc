"""bench/probe_cost_critic.py: the realized cost-to-go it checks the critics against, and a
run of the probe on a tiny training checkpoint."""
import numpy as np
import pytest
from bench_module import load_bench


@pytest.fixture(scope='module')
def probe():
    return load_bench('probe_cost_critic')


def test_cost_to_go_discounts_and_adds_the_frozen_tail(probe):
    # two robots, three steps, one cost; robot 1 has fallen by the end (its cost repeats)
    cost = np.array([[[1.0], [0.0]], [[0.0], [1.0]], [[0.0], [1.0]]])        # (T, N, K)
    g = probe.cost_to_go(cost, np.array([False, True]), gamma=0.5)
    np.testing.assert_allclose(g[:, 0, 0], [1.0, 0.0, 0.0])
    tail = 1.0 / (1.0 - 0.5)                      # c(T−1)/(1 − γ) beyond the episode
    np.testing.assert_allclose(g[:, 1, 0], [0.5 * (1 + 0.5 * (1 + 0.5 * tail)),
                                            1 + 0.5 * (1 + 0.5 * tail), 1 + 0.5 * tail])


def test_probe_runs_on_a_training_checkpoint(probe, tmp_path, capsys):
    from test_trainer import tiny

    from sdac_ros.training import Trainer
    trainer = Trainer(tiny(tmp_path / 'r', 400, resume=False))
    list(trainer.iterate())
    trainer.close()
    probe.main([str(tmp_path / 'r'), '--num-robots', '4', '--steps', '40', '--horizon', '20'])
    out = capsys.readouterr().out
    assert 'mini_cheetah, 400 steps' in out
    for name in ('tilt', 'com_height', 'contact_timing'):
        assert f'| {name} |' in out
    with pytest.raises(SystemExit):
        probe.main([str(tmp_path / 'r'), '--steps', '40', '--horizon', '40'])
