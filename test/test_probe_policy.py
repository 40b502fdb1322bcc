"""bench/probe_policy.py: the speed table averages the robots still standing (a fallen robot
is frozen with the velocity it fell at, metres per second off any walking speed)."""
from pathlib import Path

import pytest
from bench_module import load_bench

POLICY = Path(__file__).resolve().parents[1] / 'policies' / 'cassie.safetensors'


@pytest.fixture(scope='module')
def probe():
    return load_bench('probe_policy')


def test_speeds_skip_fallen_robots(probe):
    from sdac_ros.agent import Policy
    policy = Policy.from_file(POLICY)
    # the command-driven stride the policy was not trained with topples it at +1 m/s
    (cmd, mean, fell), = probe.speeds(policy, [1.0], 4, 500, 7, {'stride_gain': 0.6})
    assert cmd == 1.0 and fell >= 2
    assert mean is None or abs(mean) < 1.0      # frozen falls read −3 m/s and more
    # at a zero command nobody falls and the robots step about in place
    (_, mean0, fell0), = probe.speeds(policy, [0.0], 4, 300, 7, {})
    assert fell0 == 0 and abs(mean0) < 0.3


def test_lean_lead_counts_the_last_steps_above_the_lean(probe):
    import numpy as np
    assert probe._lean_lead(np.array([1.0, 9.0, 2.0, 9.0, 12.0, 80.0]), 8.0) == 3
    assert probe._lean_lead(np.array([1.0, 2.0]), 8.0) == 0
    assert probe._lean_lead(np.array([9.0, 10.0]), 8.0) == 2
