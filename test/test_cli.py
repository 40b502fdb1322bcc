"""Command-line tools: evaluation table, shipping a run, errors on bad input, video."""
import os
import subprocess
import sys

import pytest

from sdac_ros.training import TrainConfig, Trainer
from sdac_ros.training.evaluate import main as eval_main
from sdac_ros.training.ship import ship

TINY = {'random_start_steps': 100, 'update_every': 100, 'batch_size': 100, 'latest_steps': 50,
        'segment_length': 25, 'actor_hidden': (16, 16), 'critic_hidden': (16, 16),
        'critic_epochs': 1, 'torch_threads': 1}


@pytest.fixture(scope='module')
def run_dir(tmp_path_factory):
    path = tmp_path_factory.mktemp('run')
    cfg = TrainConfig(robot='mini_cheetah', num_envs=2, num_threads=1, total_steps=2 * 2 * 50,
                      run_dir=str(path), eval_every=100, eval_episodes=2, sdac=dict(TINY),
                      task={'episode_length': 50, 'use_trajectory_generator': True})
    trainer = Trainer(cfg)
    list(trainer.iterate())
    trainer.close()
    return path


def test_ship_writes_policy_and_card_then_eval_reads_it(run_dir, tmp_path, capsys):
    path = ship(run_dir, tmp_path, episodes=2, heldout_seeds=(7,))
    card = (tmp_path / 'mini_cheetah.md').read_text()
    assert path.is_file() and '| every cost limit holds |' in card
    row = [l for l in card.splitlines() if l.startswith('| 7 |')]    # the held-out seed's row
    assert len(row) == 1 and row[0].count('|') == 9
    assert '"use_trajectory_generator": true' in card      # task settings travel with it
    from sdac_ros.agent import Policy
    assert Policy.from_file(path).info['task']['use_trajectory_generator'] is True
    capsys.readouterr()
    assert eval_main(['--robot', 'mini_cheetah', '--policy', str(path), '--episodes', '2',
                      '--steps', '20']) == 0
    out = capsys.readouterr().out
    assert 'RMS v_x' in out and 'cost rate contact_timing' in out and 'fall rate' in out


def test_eval_sweeps_policies_and_seeds(run_dir, tmp_path, capsys):
    """Several policies × several seeds: one row each, a summary per policy whose verdict is
    the conjunction of its seeds' verdicts, and the same figures as one-seed runs."""
    import json
    ckpt = str(run_dir / 'checkpoint.safetensors')
    out_json = tmp_path / 'sweep.json'
    capsys.readouterr()
    assert eval_main(['--robot', 'mini_cheetah', '--policy', ckpt, ckpt, '--seeds', '3,4',
                      '--episodes', '2', '--steps', '20', '--json', str(out_json)]) == 0
    out = capsys.readouterr().out
    rows = [l for l in out.splitlines() if l.startswith(f'| {ckpt} |')]
    assert len(rows) == 2 * 2 + 2                         # 2 policies × 2 seeds + 2 summaries
    data = json.loads(out_json.read_text())
    assert [d['seed'] for d in data] == [3, 4, 3, 4]
    assert eval_main(['--robot', 'mini_cheetah', '--policy', ckpt, '--seed', '4',
                      '--episodes', '2', '--steps', '20', '--json', str(tmp_path / 'one.json')]) == 0
    one = json.loads((tmp_path / 'one.json').read_text())
    assert one['rms_vx'] == data[1]['rms_vx'] == data[3]['rms_vx']
    # the flag repeated adds policies (it does not replace the earlier ones)
    assert eval_main(['--robot', 'mini_cheetah', '--policy', ckpt, '--policy', ckpt,
                      '--seeds', '3,4', '--episodes', '2', '--steps', '20',
                      '--json', str(tmp_path / 'again.json')]) == 0
    again = json.loads((tmp_path / 'again.json').read_text())
    assert [d['rms_vx'] for d in again] == [d['rms_vx'] for d in data]
    # --noise: the policy's own noise, the same draws on a rerun, other figures than the mean's
    for name in ('noisy.json', 'noisy2.json'):
        assert eval_main(['--robot', 'mini_cheetah', '--policy', ckpt, '--seed', '4', '--noise',
                          '--episodes', '2', '--steps', '20', '--json', str(tmp_path / name)]) == 0
    assert "(with the policy's own noise)" in capsys.readouterr().out
    noisy = [json.loads((tmp_path / n).read_text()) for n in ('noisy.json', 'noisy2.json')]
    assert noisy[0]['rms_vx'] == noisy[1]['rms_vx'] != one['rms_vx']
    summary = [l for l in rows if '| all 2 |' in l][0]
    verdict = 'yes' if data[0]['fall_rate'] == 0 and data[1]['fall_rate'] == 0 and \
        data[0]['limits_met'] and data[1]['limits_met'] else 'no'
    assert summary.rstrip().endswith(f'| {verdict} |')


def test_eval_refuses_a_policy_of_another_robot_and_bad_seeds(run_dir, capsys):
    ckpt = str(run_dir / 'checkpoint.safetensors')
    capsys.readouterr()
    assert eval_main(['--robot', 'laikago', '--policy', ckpt]) == 2
    assert "trained on robot 'mini_cheetah'" in capsys.readouterr().err
    # a variant of the policy's robot (its `base` chain) is scored with it, and says so
    stiff = run_dir.parent / 'mini_cheetah_stiff.yaml'
    stiff.write_text(f'base: mini_cheetah\nkp: {[30.0] * 12}\n')
    assert eval_main(['--robot', str(stiff), '--policy', ckpt, '--episodes', '1',
                      '--steps', '5']) == 0
    out = capsys.readouterr()
    assert "'mini_cheetah_stiff' is a variant of it" in out.err
    assert 'mini_cheetah_stiff:' in out.out
    assert eval_main(['--robot', 'mini_cheetah', '--policy', ckpt, '--seeds', '1,x']) == 2
    assert '--seeds' in capsys.readouterr().err
    assert eval_main(['--robot', 'mini_cheetah', '--policy', ckpt, '--seeds', '1,2',
                      '--per-episode']) == 2
    assert 'one policy and one seed' in capsys.readouterr().err


def test_card_names_each_task_deviation():
    from sdac_ros.training.ship import _task_lines
    assert _task_lines({}) == []                            # the paper's task: nothing to name
    lines = _task_lines({'power_weight': 5e-4, 'mirror': True})
    assert len(lines) == 2
    assert any('power weight 0.0005' in l and "paper's reward: 1e-3" in l for l in lines)
    lines = _task_lines({'push_interval': 2.0, 'push_velocity': 0.15, 'tilt_cost_ramp_deg': 10.0})
    assert len(lines) == 2                                  # push_velocity shares push's line
    assert any('every 2.0 s' in l and 'U(-0.15, 0.15)' in l and 'never pushes' in l
               for l in lines)
    assert any('10.0°' in l and "eq. 20's indicator" in l for l in lines)
    lines = _task_lines({'assist_gains': [800.0, 80.0], 'assist_anneal_steps': 400000})
    assert len(lines) == 1 and '[800.0, 80.0]' in lines[0] and '400000 steps' in lines[0]
    lines = _task_lines({'assist_gains': [800.0, 80.0], 'assist_deadband_deg': 6.0})
    assert len(lines) == 2 and any('past a tilt of 6.0°' in l for l in lines)


def test_card_names_the_training_safeguards():
    from sdac_ros.training.ship import _safeguard_lines
    assert _safeguard_lines({'step_check_robots': 0, 'rollback_unsafe': False}) == []
    lines = _safeguard_lines({'step_check_robots': 48, 'step_check_steps': 250,
                              'step_check_noise': 2.0, 'rollback_unsafe': True})
    assert len(lines) == 2
    assert '250-step MuJoCo rollout on 48 robots (noise 2 σ)' in lines[0]
    assert 'last safe actor' in lines[1] and 'm/s' not in lines[1]
    lines = _safeguard_lines({'rollback_unsafe': True, 'rollback_margin': 0.01})
    assert len(lines) == 1 and 'more than 0.01 m/s above the best kept actor' in lines[0]
    lines = _safeguard_lines({'rollback_unsafe': True, 'rollback_backtrack': 3})
    assert len(lines) == 1 and 'the first of 3 points 1/2, 1/4' in lines[0]
    lines = _safeguard_lines({'rollback_unsafe': True, 'rollback_noise_falls': 0})
    assert len(lines) == 1 and 'fell in more than 0 episodes more than the last safe' in lines[0]


def test_ship_a_kept_policy_file_of_the_run(run_dir, tmp_path):
    """`--policy-file`: ship an exported policy (e.g. a kept best_policy copy), not the
    run's current actor; the run's checkpoint still supplies the card's facts."""
    import numpy as np
    from sdac_ros.agent import SDAC, Policy
    agent = SDAC.load(run_dir / 'checkpoint.safetensors', device='cpu')
    tensors = {k: v + 0.01 if k.startswith('actor') else v      # differs from the run's actor
               for k, v in agent.export_policy().items()}
    kept = tmp_path / 'kept.safetensors'
    Policy.from_tensors(tensors, info={'steps': 100}).save(kept)
    path = ship(run_dir, tmp_path / 'out', episodes=1, heldout_seeds=(), best_file=kept)
    card = (tmp_path / 'out' / 'mini_cheetah.md').read_text()
    assert 'training: 100 env steps' in card
    assert 'the policy kept at that evaluation, `kept.safetensors`' in card
    obs = np.random.default_rng(0).normal(size=(3, 119)).astype(np.float32)
    np.testing.assert_array_equal(Policy.from_file(path).act(obs, deterministic=True),
                                  Policy.from_file(kept).act(obs, deterministic=True))
    with pytest.raises(FileNotFoundError):
        ship(run_dir, tmp_path / 'out', episodes=1, heldout_seeds=(),
             best_file=tmp_path / 'missing.safetensors')


def test_cli_bad_input_is_one_clear_line(tmp_path, capsys):
    assert eval_main(['--robot', 'no_such_robot']) == 2
    err = capsys.readouterr().err
    assert 'unknown robot' in err and 'mini_cheetah' in err
    bogus = tmp_path / 'bogus.safetensors'
    bogus.write_bytes(b'not a safetensors file')
    assert eval_main(['--robot', 'mini_cheetah', '--policy', str(bogus)]) == 2
    assert 'sdac-eval: error' in capsys.readouterr().err


def test_video_renders_a_gif(run_dir, tmp_path):
    env = dict(os.environ, MUJOCO_GL=os.environ.get('MUJOCO_GL', 'osmesa'))
    probe = subprocess.run([sys.executable, '-c', 'import mujoco; m = mujoco.MjModel.from_xml_string('
                            '"<mujoco/>"); r = mujoco.Renderer(m, 8, 8); r.close()'],
                           env=env, capture_output=True, timeout=60)
    if probe.returncode != 0:
        pytest.skip('no offscreen OpenGL here (install libosmesa6 for MUJOCO_GL=osmesa)')
    out = tmp_path / 'v.gif'
    proc = subprocess.run([sys.executable, '-m', 'sdac_ros.training.video', '--robot',
                           'mini_cheetah', '--policy', str(run_dir / 'checkpoint.safetensors'),
                           '--out', str(out), '--width', '64', '--height', '48', '--fps', '2',
                           '--seed', '3'],
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    # the summary names the seed and whether (and when) the robot fell
    assert '(seed 3, ' in proc.stdout
    assert 'no fall' in proc.stdout or 'the robot fell at' in proc.stdout
    from PIL import Image
    with Image.open(out) as im:
        assert im.n_frames > 10 and im.size == (64, 48)


def test_per_episode_rows_add_up_to_the_table(capsys):
    import numpy as np

    from sdac_ros.training.evaluate import evaluate, format_episodes

    res = evaluate(lambda o: np.zeros((o.shape[0], 12)), robot='mini_cheetah', episodes=3,
                   steps=30, seed=7)
    rows = res.per_episode
    assert len(rows) == 3 and all(-1.0 <= r['cmd_vx'] <= 2.0 for r in rows)
    assert all(-0.5 <= r['cmd_wz'] <= 0.5 for r in rows)
    # no falls standing still: every episode has all 30 steps, so the pooled RMS is the
    # root of the mean of the per-episode mean squares
    assert res.fall_rate == 0
    pooled = np.sqrt(np.mean([r['rms_vx'] ** 2 for r in rows]))
    assert abs(pooled - res.rms_vx) < 1e-9
    # standing still: the error is about the command itself
    for r in rows:
        assert abs(r['mean_vx']) < 0.2 and abs(r['rms_vx'] - abs(r['cmd_vx'])) < 0.2
    table = format_episodes(res)
    assert table.count('\n') == 1 + 3 and '| cmd v_x |' in table
    assert eval_main(['--robot', 'mini_cheetah', '--episodes', '2', '--steps', '10',
                      '--per-episode']) == 0
    # a policy trained on focused commands is still evaluated on the full ranges
    focused = evaluate(lambda o: np.zeros((o.shape[0], 12)), robot='mini_cheetah', episodes=3,
                       steps=30, seed=7, task_overrides={
                           'command_focus_fraction': 1.0,
                           'command_focus_ranges': {'vx': [0.0, 0.01]}})
    assert [r['cmd_vx'] for r in focused.per_episode] == [r['cmd_vx'] for r in rows]
    assert '| cmd v_x | mean v_x |' in capsys.readouterr().out


def test_train_num_threads_flag_reaches_the_config(tmp_path, capsys):
    from sdac_ros.training.cli import main as train_main
    # a bad value is one clear line (exit 2) and creates nothing
    assert train_main(['--num-threads', '0', '--run-dir', str(tmp_path / 'r')]) == 2
    assert 'num_threads must be >= 1, got 0' in capsys.readouterr().err
    assert not (tmp_path / 'r').exists()


def test_card_status_names_held_out_seeds_that_fall():
    """The status line judges the walking targets on the evaluation seed and says whether
    the held-out seeds keep every limit without a fall."""
    from sdac_ros.training.evaluate import EvalResult
    from sdac_ros.training.ship import _status

    def res(rms, fall):
        return EvalResult(episodes=2, steps=50, mean_return=-1.0, rms_vx=rms, rms_wz=0.1,
                          cost_rates=[0.0, 0.0, 0.1], cost_limits=[0.025, 0.025, 0.4],
                          cost_names=['tilt', 'com_height', 'contact_timing'], fall_rate=fall)

    good = _status(res(0.2, 0.0), [(1, res(0.22, 0.0)), (2, res(0.3, 0.0))])
    assert good.startswith('meets') and 'all 2 held-out seeds' in good
    mixed = _status(res(0.2, 0.0), [(1, res(0.22, 0.0)), (2, res(0.2, 0.05))])
    assert mixed.startswith('meets') and 'held-out seed(s) 2 it falls' in mixed
    assert _status(res(0.4, 0.0), []).startswith('INTERIM')


def test_evaluation_scores_eq20_tilt_whatever_the_training_surrogate():
    """A policy trained on the graded tilt surrogate is scored with eq. 20's indicator."""
    import numpy as np

    from sdac_ros.task import LocomotionEnv, TaskConfig
    from sdac_ros.training.evaluate import evaluate

    # front hips and knees flexed, rear legs at the reference: a steady lean of ~13° < 15°
    lean = np.array([0.0, 0.2, 0.2] * 2 + [0.0] * 6)
    act = lambda o: np.tile(lean, (o.shape[0], 1))  # noqa: E731
    ramp = {'tilt_cost_ramp_deg': 10.0}
    env = LocomotionEnv('mini_cheetah', num_envs=2, config=TaskConfig(episode_length=60, **ramp),
                        seed=1)
    try:
        obs = env.reset(seed=1)
        tilt = [env.step(act(obs)).costs[:, 0] for _ in range(60)]
    finally:
        env.close()
    assert np.mean(tilt[-20:]) > 0.5                 # the surrogate sees the lean in training
    res = evaluate(act, robot='mini_cheetah', episodes=2, steps=60, seed=1,
                   task_overrides=ramp)
    plain = evaluate(act, robot='mini_cheetah', episodes=2, steps=60, seed=1)
    assert res.fall_rate == 0 and res.cost_rates[0] == 0.0     # 13° < 15°: C1 = 0
    assert res.cost_rates == plain.cost_rates
