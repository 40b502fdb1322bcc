"""bench/probe_placement.py: the feedback acts on the swing legs only, with the stated gains;
zero gains run the plain reference; bad options are refused."""
from pathlib import Path

import numpy as np
import pytest
from bench_module import load_bench

RECIPE = str(Path(__file__).resolve().parents[1] / 'config' / 'train_cassie.yaml')


@pytest.fixture(scope='module')
def probe():
    return load_bench('probe_placement')


def test_offsets_act_on_the_swing_joint_of_swing_legs_only(probe):
    d_x = np.array([0.1, -0.2, 0.05])
    v_x = np.array([0.3, 0.0, -0.4])
    v_cmd = np.array([0.0, 0.5, -0.4])
    swing = np.array([[True, False], [False, True], [False, False]])
    out = probe.placement_offsets(d_x, v_x, v_cmd, swing, np.array([2, 7]), (-0.6, 0.2), 10)
    expected = np.zeros((3, 10))
    expected[0, 2] = -0.6 * 0.1 + 0.2 * 0.3            # leg 0 swings: its joint 2
    expected[1, 7] = -0.6 * -0.2 + 0.2 * (0.0 - 0.5)   # leg 1 swings: its joint 7
    np.testing.assert_allclose(out, expected)           # robot 2: both feet planted, nothing
    zero = probe.placement_offsets(d_x, v_x, v_cmd, swing, np.array([2, 7]), (0.0, 0.0), 10)
    assert not zero.any()


def test_heading_terms_of_the_standing_robot(probe):
    import mujoco
    from sdac_ros.task import LocomotionEnv, TaskConfig
    env = LocomotionEnv('cassie', num_envs=2, seed=0,
                        config=TaskConfig(use_trajectory_generator=True, foot_lift_height=0.01))
    try:
        env.reset(seed=0)
        ids = [mujoco.mj_name2id(env.fleet.model, mujoco.mjtObj.mjOBJ_SITE, s)
               for s in env.spec.foot_sites]
        d_x, v_x, swing = probe.heading_terms(env, mujoco.MjData(env.fleet.model), ids)
    finally:
        env.close()
    # at reset the CoM stands over the feet (a few cm at most) and nothing moves
    assert np.all(np.abs(d_x) < 0.1) and np.allclose(v_x, 0.0)
    assert swing.shape == (2, 2) and swing.dtype == bool


def test_run_and_refusals(probe, capsys):
    args = ['--config', RECIPE, '--swing-joints',
            'left_hip_pitch,right_hip_pitch', '--gains', '0,0;-0.6,0', '--sigmas', '0.01',
            '--robots', '2', '--seeds', '1', '--steps', '12']
    assert probe.main(args) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith('| ')]
    assert len(rows) == 3 and rows[1].startswith('| +0.00 | +0.00 | 0.010 |')
    with pytest.raises(SystemExit, match='not joints of cassie'):
        probe.main(args[:3] + ['left_hip_pitch,nope'] + args[4:])
    with pytest.raises(SystemExit):
        probe.main(args[:5] + ['0,0,1'] + args[6:])
