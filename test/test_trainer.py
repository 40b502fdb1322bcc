"""The training loop: exact resume after an interruption, evaluation and logs."""
import csv

import numpy as np
import pytest
import torch

from sdac_ros.training import TrainConfig, Trainer, format_progress
from sdac_ros.training.config import CONFIRM_SEED

TINY_SDAC = {'random_start_steps': 200, 'update_every': 100, 'batch_size': 200,
             'latest_steps': 100, 'segment_length': 25, 'actor_hidden': (16, 16),
             'critic_hidden': (16, 16), 'critic_epochs': 2, 'torch_threads': 1}


def tiny(run_dir, total_steps, **kw):
    kw.setdefault('eval_every', 0)
    return TrainConfig(robot='mini_cheetah', num_envs=4, num_threads=1, total_steps=total_steps,
                       run_dir=str(run_dir), seed=3, sdac=dict(TINY_SDAC),
                       task={'episode_length': 50}, **kw)


def actor_params(trainer):
    return torch.nn.utils.parameters_to_vector(trainer.agent.actor.parameters()).detach()


def run(trainer):
    rows = list(trainer.iterate())
    trainer.close()
    return rows


def force_falls(monkeypatch, trainer, fallen):
    """Make the trainer's robots count as fallen (or standing) at every step: `fallen` a bool
    for the whole fleet or one per robot; the fall share that a gated schedule (or the
    explorers' fall rate) sees, set by the test."""
    real_step = trainer.env.step

    def step(actions):
        res = real_step(actions)
        res.info['fallen'][:] = fallen
        return res
    monkeypatch.setattr(trainer.env, 'step', step)
    return trainer


def test_interrupted_and_resumed_run_ends_where_the_uninterrupted_one_does(tmp_path):
    total = 4 * 50 * 4                        # 4 episode rounds of 4 robots × 50 steps
    straight = Trainer(tiny(tmp_path / 'a', total, resume=False))
    run(straight)
    # the same run, stopped after 2 rounds (a new process would start from the checkpoint)
    first = Trainer(tiny(tmp_path / 'b', total // 2, resume=False))
    run(first)
    assert first.updates > 0
    resumed = Trainer(tiny(tmp_path / 'b', total, resume=True))
    assert resumed.steps == total // 2 and resumed.rounds == 2
    run(resumed)
    assert resumed.steps == straight.steps and resumed.updates == straight.updates
    a, b = actor_params(straight), actor_params(resumed)
    assert not torch.equal(a, actor_params(Trainer(tiny(tmp_path / 'c', 0, resume=False))))
    torch.testing.assert_close(b, a, rtol=1e-5, atol=1e-6)


def test_progress_log_and_evaluation(tmp_path):
    cfg = tiny(tmp_path / 'e', 2 * 4 * 50, resume=False)
    cfg.eval_every, cfg.eval_episodes = 200, 2
    trainer = Trainer(cfg)
    rows = run(trainer)
    assert [r['steps'] for r in rows] == [200, 400]
    line = format_progress(rows[-1])
    assert 'tilt=' in line and 'contact_timing=' in line and 'eval:' in line
    with open(tmp_path / 'e' / 'progress.csv') as f:
        logged = list(csv.DictReader(f))
    assert len(logged) == 2 and 'cost_tilt' in logged[0] and 'critic_loss/reward' in logged[1]
    # round/<kind> counts every update of the round by its policy-step kind
    # (trust_region, recovery or none; a warm-up update is also counted in round/warmup)
    before = 0
    for row in rows:
        kinds = [row.get(f'round/{kind}', 0) for kind in ('trust_region', 'recovery', 'none')]
        assert all(isinstance(v, int) for v in kinds) and sum(kinds) == row['updates'] - before
        assert row['updates'] > before
        before = row['updates']
    ev = rows[-1]['eval']
    assert ev['episodes'] == 2 and len(ev['cost_rates']) == 3
    assert np.isfinite(ev['mean_return'])


def test_bad_training_config_is_named():
    with pytest.raises(ValueError, match='num_envs'):
        TrainConfig(num_envs=0)
    with pytest.raises(KeyError, match='batchsize'):
        TrainConfig.from_dict({'batchsize': 3})
    with pytest.raises(ValueError, match='preset'):
        TrainConfig(preset='slow')


def test_warm_start_branches_a_run_with_new_settings(tmp_path):
    source = Trainer(tiny(tmp_path / 'src', 2 * 4 * 50, resume=False))
    run(source)
    cfg = tiny(tmp_path / 'branch', 4 * 4 * 50, init_from=str(tmp_path / 'src'))
    cfg.sdac['critic_minibatch'] = 50                       # a changed, non-architecture field
    cfg.sdac['cost_limits'] = [0.005, 0.005, 0.4]           # a tighter training limit
    branch = Trainer(cfg)
    assert branch.steps == source.steps and branch.updates == source.updates
    assert branch.agent.cfg.critic_minibatch == 50
    assert branch.agent.cfg.cost_limits == (0.005, 0.005, 0.4)
    assert branch.lineage == [{'from': str(tmp_path / 'src' / 'checkpoint.safetensors'),
                               'steps': 400, 'preset': 'fast',
                               'sdac': {**TINY_SDAC, 'actor_hidden': [16, 16],
                                        'critic_hidden': [16, 16]}}]
    torch.testing.assert_close(actor_params(branch), actor_params(source))
    run(branch)
    assert branch.steps == 4 * 4 * 50
    assert Trainer(tiny(tmp_path / 'branch', 4 * 4 * 50)).lineage == branch.lineage  # resumed
    from sdac_ros.training.ship import ship
    ship(tmp_path / 'branch', tmp_path / 'card', episodes=1, heldout_seeds=())
    assert 'warm start: the first 400 steps' in (tmp_path / 'card' / 'mini_cheetah.md').read_text()
    with open(tmp_path / 'branch' / 'progress.csv') as f:    # the source's curve continues
        assert [int(r['steps']) for r in csv.DictReader(f)] == [200, 400, 600, 800]
    # the architecture must match; the run's own checkpoint is not a source
    bad = tiny(tmp_path / 'wide', 400, init_from=str(tmp_path / 'src'))
    bad.sdac['actor_hidden'] = (32, 32)
    with pytest.raises(ValueError, match='actor_hidden'):
        Trainer(bad)
    with pytest.raises(FileNotFoundError, match='init_from'):
        Trainer(tiny(tmp_path / 'none', 400, init_from=str(tmp_path / 'missing')))


def test_critic_warmup_of_a_branch_counts_from_the_branch_point(tmp_path):
    """critic_warmup_updates with init_from: the branch's own first N updates leave the actor
    alone (the source's update count does not use them up), also across a resume."""
    run(Trainer(tiny(tmp_path / 'src', 2 * 4 * 50, resume=False)))
    cfg = tiny(tmp_path / 'br', 3 * 4 * 50, init_from=str(tmp_path / 'src'),
               critic_warmup_updates=2)
    branch = Trainer(cfg)
    start, before = branch.updates, actor_params(branch).clone()
    assert start > 2                                      # the source already did more than N
    run(branch)
    assert branch.updates - start == 2                    # one more round: 2 updates, both warm-up
    torch.testing.assert_close(actor_params(branch), before, rtol=0, atol=0)
    resumed = Trainer(tiny(tmp_path / 'br', 4 * 4 * 50, critic_warmup_updates=2))
    assert resumed.start_updates == start
    run(resumed)                                          # warm-up over: policy steps
    assert not torch.equal(actor_params(resumed), before)


def test_warm_start_takes_this_runs_entropy_setting(tmp_path):
    """A branch may change β or switch to adaptive β: the source's β is not restored."""
    run(Trainer(tiny(tmp_path / 'src', 2 * 4 * 50, resume=False)))       # fixed β = 0.001
    cfg = tiny(tmp_path / 'beta0', 400, init_from=str(tmp_path / 'src'))
    cfg.sdac['entropy_coef'] = 0.0
    assert Trainer(cfg).agent.beta == 0.0
    cfg = tiny(tmp_path / 'adaptive', 3 * 4 * 50, init_from=str(tmp_path / 'src'))
    cfg.sdac.update(entropy='adaptive', entropy_coef=0.01)
    branch = Trainer(cfg)
    assert branch.agent.beta == pytest.approx(0.01)          # starts at this run's coefficient
    run(branch)
    assert branch.agent.beta != pytest.approx(0.01)          # and adapts from there
    resumed = Trainer(tiny(tmp_path / 'adaptive', 3 * 4 * 50))   # its own checkpoint: exact
    assert resumed.agent.beta == branch.agent.beta


def test_resume_drops_log_rows_written_after_the_checkpoint(tmp_path):
    first = Trainer(tiny(tmp_path / 'r', 2 * 4 * 50, resume=False))
    run(first)
    log = tmp_path / 'r' / 'progress.csv'
    with open(log) as f:
        rows = list(csv.DictReader(f))
    with open(log, 'a', newline='') as f:                  # a row from a run killed later
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writerow({**rows[-1], 'steps': '600'})
    resumed = Trainer(tiny(tmp_path / 'r', 3 * 4 * 50))
    run(resumed)
    with open(log) as f:
        assert [int(r['steps']) for r in csv.DictReader(f)] == [200, 400, 600]


def test_best_policy_must_also_pass_a_held_out_seed(tmp_path, monkeypatch):
    """A lucky evaluation on the fixed seed is not saved as best unless the held-out
    seed also keeps every limit without a fall; the score is the mean RMS of both."""
    from sdac_ros.training import evaluate as ev
    from sdac_ros.training import trainer as tr

    def fake(rms, fall):
        return ev.EvalResult(episodes=2, steps=50, mean_return=-1.0, rms_vx=rms, rms_wz=0.1,
                             cost_rates=[0.0, 0.0, 0.1], cost_limits=[0.025, 0.025, 0.4],
                             cost_names=['tilt', 'com_height', 'contact_timing'],
                             fall_rate=fall)

    plan = iter([                      # (seed, rms, fall rate) per call, in order
        (tr.EVAL_SEED, 0.5, 0.0), (CONFIRM_SEED, 0.6, 0.0),   # saved, score 0.55
        (tr.EVAL_SEED, 0.3, 0.0), (CONFIRM_SEED, 0.4, 0.1),   # held-out falls: not saved
        (tr.EVAL_SEED, 0.5, 0.0), (CONFIRM_SEED, 0.7, 0.0),   # score 0.6 > 0.55: not saved
        (tr.EVAL_SEED, 0.45, 0.0), (CONFIRM_SEED, 0.5, 0.0),  # score 0.475: saved
    ])

    def evaluate(act, robot, episodes, seed, task_overrides, num_threads):
        want, rms, fall = next(plan)
        assert seed == want
        return fake(rms, fall)

    monkeypatch.setattr(ev, 'evaluate', evaluate)
    trainer = Trainer(tiny(tmp_path / 'b', 0, resume=False))
    saved = [bool(trainer.run_evaluation().get('saved_best')) for _ in range(4)]
    assert saved == [True, False, False, True]
    assert trainer.best_rms_vx() == pytest.approx(0.475)
    assert (tmp_path / 'b' / 'best_policy.safetensors').is_file()
    with open(tmp_path / 'b' / 'eval.csv') as f:
        rows = list(csv.DictReader(f))
    assert [r['confirm_rms_vx'] for r in rows] == ['0.6', '0.4', '0.7', '0.5']
    trainer.close()


def test_best_policy_must_pass_every_confirm_seed(tmp_path, monkeypatch):
    """confirm_seeds = [7, 8, 9]: a candidate is saved only when all three held-out seeds keep
    every limit without a fall; the score is the mean RMS over its four seeds, and eval.csv
    records the confirmations' mean RMS and worst fall rate."""
    from sdac_ros.training import evaluate as ev
    from sdac_ros.training import trainer as tr

    def fake(rms, fall, limits=True):
        return ev.EvalResult(episodes=2, steps=50, mean_return=-1.0, rms_vx=rms, rms_wz=0.1,
                             cost_rates=[0.0, 0.0, 0.1 if limits else 0.5],
                             cost_limits=[0.025, 0.025, 0.4],
                             cost_names=['tilt', 'com_height', 'contact_timing'],
                             fall_rate=fall)

    plan = iter([
        (tr.EVAL_SEED, fake(0.4, 0.0)), (7, fake(0.5, 0.0)), (8, fake(0.5, 0.05)),
        (9, fake(0.5, 0.0)),                                  # one held-out fall: not saved
        (tr.EVAL_SEED, fake(0.4, 0.0)), (7, fake(0.5, 0.0)), (8, fake(0.6, 0.0)),
        (9, fake(0.5, 0.0, limits=False)),                    # a broken limit: not saved
        (tr.EVAL_SEED, fake(0.4, 0.0)), (7, fake(0.5, 0.0)), (8, fake(0.6, 0.0)),
        (9, fake(0.7, 0.0)),                                  # saved, score 0.55
    ])

    def evaluate(act, robot, episodes, seed, task_overrides, num_threads):
        want, res = next(plan)
        assert seed == want
        return res

    monkeypatch.setattr(ev, 'evaluate', evaluate)
    trainer = Trainer(tiny(tmp_path / 'c', 0, resume=False, confirm_seeds=[7, 8, 9]))
    saved = [bool(trainer.run_evaluation().get('saved_best')) for _ in range(3)]
    assert saved == [False, False, True]
    assert trainer.best_rms_vx() == pytest.approx(0.55)
    with open(tmp_path / 'c' / 'eval.csv') as f:
        rows = list(csv.DictReader(f))
    assert [float(r['confirm_rms_vx']) for r in rows] == pytest.approx([0.5, 0.5333333, 0.6])
    assert [r['confirm_fall_rate'] for r in rows] == ['0.05', '0.0', '0.0']
    assert [r['confirm_limits_met'] for r in rows] == ['True', 'False', 'True']
    trainer.close()


@pytest.mark.parametrize('seeds', [[], [12345], [7, 7], [True], ['7'], 7])
def test_confirm_seeds_are_checked(tmp_path, seeds):
    with pytest.raises(ValueError, match='confirm_seeds'):
        tiny(tmp_path / 'x', 0, confirm_seeds=seeds)


def test_candidates_keep_the_k_best_safe_evaluations(tmp_path, monkeypatch):
    """keep_candidates = 2: the policies of the two lowest-RMS safe evaluations stay in
    candidates/ (named by step, RMS in their info); unsafe ones are never kept."""
    from sdac_ros.agent import Policy
    from sdac_ros.training import evaluate as ev

    rms_plan = iter([(0.5, 0.0), (0.3, 0.1), (0.4, 0.0), (0.6, 0.0), (0.35, 0.0)])

    def evaluate(act, robot, episodes, seed, task_overrides, num_threads):
        rms, fall = next(rms_plan) if seed == 12345 else (9.0, 1.0)   # confirmations fail
        return ev.EvalResult(episodes=2, steps=50, mean_return=-1.0, rms_vx=rms, rms_wz=0.1,
                             cost_rates=[0.0, 0.0, 0.1], cost_limits=[0.025, 0.025, 0.4],
                             cost_names=['tilt', 'com_height', 'contact_timing'],
                             fall_rate=fall)

    monkeypatch.setattr(ev, 'evaluate', evaluate)
    cfg = tiny(tmp_path / 'c', 0, resume=False)
    cfg.keep_candidates = 2
    trainer = Trainer(cfg)
    kept = []
    for i in range(5):
        trainer.steps = 1000 * (i + 1)                 # candidates are named by step
        kept.append(bool(trainer.run_evaluation().get('kept_candidate')))
    trainer.close()
    assert kept == [True, False, True, False, True]    # 0.3 fell; 0.6 is not among the 2 best
    files = sorted((tmp_path / 'c' / 'candidates').glob('policy_*.safetensors'))
    assert [f.name for f in files] == ['policy_000003000.safetensors',
                                       'policy_000005000.safetensors']
    assert [Policy.from_file(f).info['eval_rms_vx'] for f in files] == [0.4, 0.35]
    # a kept policy names its robot and the YAML it was trained with (load_policy_robot)
    from sim_bridge.robot import load_policy_robot
    info = Policy.from_file(files[0]).info
    assert info['robot'] == trainer.spec.name and info['robot_file'] == str(trainer.spec.source)
    assert load_policy_robot(info).name == trainer.spec.name


def test_best_checkpoint_branches_from_the_best_evaluation(tmp_path, monkeypatch):
    """Each new best policy also writes the full checkpoint of that round; a run branched
    from it (same settings) ends where the uninterrupted run ends."""
    import json

    from sdac_ros.agent import checkpoint
    from sdac_ros.training import evaluate as ev
    from sdac_ros.training.trainer import BEST_CHECKPOINT

    plan = iter([0.5, 9.0, 0.4, 0.6])   # RMS per round; 9.0 falls: best at rounds 1 and 3

    def evaluate(act, robot, episodes, seed, task_overrides, num_threads):
        if seed == 12345:
            evaluate.rms = next(plan)
        fall = 0.5 if evaluate.rms > 1.0 else 0.0
        return ev.EvalResult(episodes=2, steps=50, mean_return=-1.0, rms_vx=evaluate.rms,
                             rms_wz=0.1, cost_rates=[0.0, 0.0, 0.1],
                             cost_limits=[0.025, 0.025, 0.4],
                             cost_names=['tilt', 'com_height', 'contact_timing'],
                             fall_rate=fall)

    monkeypatch.setattr(ev, 'evaluate', evaluate)
    total = 4 * 4 * 50                                 # 4 episode rounds of 4 robots × 50 steps
    straight = Trainer(tiny(tmp_path / 'a', total, resume=False, eval_every=200))
    run(straight)
    best = tmp_path / 'a' / BEST_CHECKPOINT
    _, meta = checkpoint.load_file(best)
    assert json.loads(meta['trainer'])['steps'] == 600    # round 3, not the later round 4

    branch = Trainer(tiny(tmp_path / 'b', total, resume=False, init_from=str(best)))
    assert branch.steps == 600
    run(branch)
    torch.testing.assert_close(actor_params(branch), actor_params(straight), rtol=0, atol=1e-6)

    off = Trainer(tiny(tmp_path / 'c', 200, resume=False, eval_every=200,
                       keep_best_checkpoint=False))
    plan = iter([0.5])
    run(off)
    assert (tmp_path / 'c' / 'best_policy.safetensors').is_file()
    assert not (tmp_path / 'c' / BEST_CHECKPOINT).exists()


def test_without_random_start_the_first_update_waits_for_a_full_segment(tmp_path):
    # 4 robots, an update every 100 steps (25 per robot) but segments of 50 steps per robot:
    # the first update can only come at 200 steps; before, maybe_update must not raise
    sdac = dict(TINY_SDAC, random_start_steps=0, segment_length=50)
    cfg = TrainConfig(robot='mini_cheetah', num_envs=4, num_threads=1, total_steps=400,
                      run_dir=str(tmp_path / 'r'), seed=3, eval_every=0, sdac=sdac,
                      task={'episode_length': 50}, resume=False)
    trainer = Trainer(cfg)
    rows = run(trainer)
    assert trainer.updates > 0
    assert min(r['steps'] for r in rows) >= 4 * 50


def test_zero_head_gain_starts_from_the_reference_pose(tmp_path):
    from sdac_ros.agent.networks import Actor
    actor = Actor(7, 3, (16, 16), init_log_std=-5.0, head_gain=0.0)
    mean, log_std = actor.dist_params(10.0 * torch.randn(32, 7))
    assert torch.equal(mean, torch.zeros_like(mean))
    torch.testing.assert_close(log_std, torch.full_like(log_std, -5.0))


def test_recipe_yaml_inherits_its_base_and_merges_sdac_and_task(tmp_path):
    (tmp_path / 'base.yaml').write_text(
        'robot: mini_cheetah\nseed: 4\nsdac: {critic_epochs: 5, update_every: 1000}\n'
        'task: {use_trajectory_generator: true, foot_lift_height: 0.05}\n')
    (tmp_path / 'recipe.yaml').write_text(
        'base: base.yaml\nrobot: cassie\nsdac: {update_every: 2000, risk_level: 0.5}\n'
        'task: {foot_lift_height: 0.01}\n')
    cfg = TrainConfig.from_yaml(tmp_path / 'recipe.yaml', seed=None, total_steps=10)
    assert (cfg.robot, cfg.seed, cfg.total_steps) == ('cassie', 4, 10)
    assert cfg.sdac == {'critic_epochs': 5, 'update_every': 2000, 'risk_level': 0.5}
    assert cfg.task == {'use_trajectory_generator': True, 'foot_lift_height': 0.01}
    (tmp_path / 'loop.yaml').write_text('base: loop.yaml\n')
    with pytest.raises(ValueError, match='base cycle'):
        TrainConfig.from_yaml(tmp_path / 'loop.yaml')
    (tmp_path / 'bad.yaml').write_text('base: base.yaml\nbogus: 1\n')
    with pytest.raises(KeyError, match='bogus'):
        TrainConfig.from_yaml(tmp_path / 'bad.yaml')


@pytest.mark.parametrize('name', ['train.yaml', 'train_laikago.yaml', 'train_cassie.yaml',
                                  'train_cassie_coupled.yaml'])
def test_shipped_training_recipes_are_valid(name):
    from sdac_ros.task import TaskConfig
    from sdac_ros.training.trainer import build_sdac_config
    from sim_bridge.paths import config_dir
    from sim_bridge.robot import load_robot

    cfg = TrainConfig.from_yaml(config_dir() / name)
    load_robot(cfg.robot)
    build_sdac_config(cfg)               # raises on an unknown or invalid SDAC field
    TaskConfig(**cfg.task)               # raises on an unknown or invalid task field
    if name != 'train.yaml':
        base = TrainConfig.from_yaml(config_dir() / 'train.yaml')
        assert cfg.num_envs == base.num_envs
        assert cfg.sdac['update_every'] == base.sdac['update_every']     # inherited


def test_carried_run_goes_on_from_a_small_checkpoint(tmp_path, capsys):
    """sdac-carry drops the replay (the part that does not fit a repository); a run
    warm-started from the carried state continues the source's counters, networks and
    learning curve, and refills the replay before its next update."""
    from sdac_ros.agent import checkpoint
    from sdac_ros.training.carry import main as carry_main
    source = Trainer(tiny(tmp_path / 'src', 2 * 4 * 50, resume=False))
    run(source)
    assert carry_main([str(tmp_path / 'src'), '--out', str(tmp_path / 'carried')]) == 0
    assert 'init-from' in capsys.readouterr().out
    tensors, meta = checkpoint.load_file(tmp_path / 'carried' / 'checkpoint.safetensors')
    full, _ = checkpoint.load_file(tmp_path / 'src' / 'checkpoint.safetensors')
    assert meta['include_replay'] is False and not any(k.startswith('replay.') for k in tensors)
    assert set(tensors) == {k for k in full if not k.startswith('replay.')}
    assert (tmp_path / 'carried' / 'progress.csv').is_file()
    go_on = Trainer(tiny(tmp_path / 'next', 4 * 4 * 50, init_from=str(tmp_path / 'carried')))
    assert go_on.steps == source.steps and go_on.updates == source.updates
    torch.testing.assert_close(actor_params(go_on), actor_params(source))
    assert len(go_on.agent.replay) == 0
    run(go_on)
    assert go_on.steps == 4 * 4 * 50 and go_on.updates > source.updates
    with open(tmp_path / 'next' / 'progress.csv') as f:
        assert [int(r['steps']) for r in csv.DictReader(f)] == [200, 400, 600, 800]
    # bad input: no checkpoint, or writing over the run itself
    assert carry_main([str(tmp_path / 'missing')]) == 2
    assert carry_main([str(tmp_path / 'src'), '--out', str(tmp_path / 'src')]) == 2
    assert 'error' in capsys.readouterr().err


def test_warm_start_from_a_policy_file_with_critic_warmup(tmp_path, caplog):
    """init_policy takes a policy file's actor and normaliser (critics fresh); the first
    critic_warmup_updates updates leave the actor alone, later ones step it."""
    from sdac_ros.agent import Policy
    source = Trainer(tiny(tmp_path / 'src', 2 * 4 * 50, resume=False))
    run(source)
    pol_path = tmp_path / 'policy.safetensors'
    pol_path.write_bytes(source.policy_bytes())
    cfg = tiny(tmp_path / 'ft', 4 * 4 * 50, init_policy=str(pol_path), critic_warmup_updates=2)
    cfg.task['mirror'] = True                                  # differs from the policy's task
    cfg.task.update(push_interval=2.0, push_velocity=0.1)      # training-only: not named
    with caplog.at_level('WARNING'):
        ft = Trainer(cfg)
    assert 'mirror' in caplog.text and 'push_interval' not in caplog.text
    assert ft.steps == 0 and ft.updates == 0 and len(ft.agent.replay) == 0
    # the trained actor acts from the first step: no uniform random start
    assert ft.sdac_cfg.random_start_steps == 0 == ft.agent.cfg.random_start_steps
    assert source.sdac_cfg.random_start_steps == TINY_SDAC['random_start_steps']
    theta0 = actor_params(source)
    torch.testing.assert_close(actor_params(ft), theta0)
    obs = np.random.default_rng(0).standard_normal((3, ft.agent.obs_dim)).astype(np.float32)
    np.testing.assert_allclose(ft.agent.normalizer.normalize(torch.from_numpy(obs)).numpy(),
                               source.agent.normalizer.normalize(torch.from_numpy(obs)).numpy(),
                               rtol=1e-5, atol=1e-5)
    rows = run(ft)
    warm = [r for r in rows if r.get('step/warmup')]
    assert warm, 'no warm-up update was logged'
    assert not torch.equal(actor_params(ft), theta0)           # later updates stepped it
    assert ft.lineage[0]['policy'] and ft.lineage[0]['from'] == str(pol_path)
    # check the warm-up alone: 2 updates, no policy step
    cfg2 = tiny(tmp_path / 'ft2', 200 + 2 * 100, init_policy=str(pol_path),
                critic_warmup_updates=100)
    ft2 = Trainer(cfg2)
    run(ft2)
    assert ft2.updates >= 1
    torch.testing.assert_close(actor_params(ft2), theta0)
    # bad input
    with pytest.raises(ValueError, match='exclusive'):
        tiny(tmp_path / 'x', 10, init_policy=str(pol_path), init_from=str(tmp_path / 'src'))
    with pytest.raises(ValueError, match='critic_warmup_updates'):
        tiny(tmp_path / 'x', 10, critic_warmup_updates=-1)
    with pytest.raises(FileNotFoundError):
        Trainer(tiny(tmp_path / 'y', 10, init_policy=str(tmp_path / 'missing.safetensors')))
    wide = tiny(tmp_path / 'z', 10, init_policy=str(pol_path))
    wide.sdac['actor_hidden'] = (32, 32)
    with pytest.raises(ValueError, match='does not match'):
        Trainer(wide)
    # a variant of the policy's robot (its `base` chain) may start from it; another may not
    stiff = tmp_path / 'mini_cheetah_stiff.yaml'
    stiff.write_text(f'base: mini_cheetah\nkp: {[30.0] * 12}\n')
    var = tiny(tmp_path / 'v', 10, init_policy=str(pol_path))
    var.robot = str(stiff)
    with caplog.at_level('INFO'):
        tv = Trainer(var)
    assert 'variant' in caplog.text
    torch.testing.assert_close(actor_params(tv), theta0)
    tv.close()
    other = tiny(tmp_path / 'o', 10, init_policy=str(pol_path))
    other.robot = 'laikago'
    with pytest.raises(ValueError, match="policy for 'mini_cheetah'"):
        Trainer(other)


def test_a_resumed_run_steps_at_its_checkpoint_rate(tmp_path):
    """Resuming keeps the checkpoint's SDAC settings for the training loop too: a changed
    update_every in the config is ignored (with a warning), not half applied."""
    first = Trainer(tiny(tmp_path / 'r', 2 * 4 * 50, resume=False))
    run(first)
    cfg = tiny(tmp_path / 'r', 4 * 4 * 50)
    cfg.sdac['update_every'] = 50
    resumed = Trainer(cfg)
    assert resumed.sdac_cfg.update_every == TINY_SDAC['update_every'] == \
        resumed.agent.cfg.update_every
    before = resumed.updates
    run(resumed)
    # 400 more steps at one update per 100 steps (not per 50)
    assert resumed.updates - before == (4 * 4 * 50 - 2 * 4 * 50) // TINY_SDAC['update_every']


def test_a_second_process_cannot_train_in_a_busy_run_dir(tmp_path):
    import subprocess
    import sys

    from sdac_ros.training.trainer import LOCK, RunDirInUse

    run_dir = tmp_path / 'run'
    run_dir.mkdir()
    # another process holds the folder's lock, as a running trainer does
    holder = subprocess.Popen(
        [sys.executable, '-c',
         'import fcntl, os, sys, time\n'
         f'f = open({str(run_dir / LOCK)!r}, "a+"); fcntl.flock(f, fcntl.LOCK_EX)\n'
         'f.seek(0); f.truncate(); f.write(str(os.getpid())); f.flush()\n'
         'print("locked", flush=True); time.sleep(60)\n'],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == 'locked'
        with pytest.raises(RunDirInUse, match=rf'in use by another trainer \(pid {holder.pid}\)'):
            Trainer(tiny(run_dir, 200))
        assert not (run_dir / 'progress.csv').exists()      # nothing of the folder touched
    finally:
        holder.kill()
        holder.wait()
    # the kernel dropped the dead holder's lock: the folder is free again
    first = Trainer(tiny(run_dir, 200))
    second = Trainer(tiny(run_dir, 200))      # trainers of one process share the lock
    second.close()
    first.close()
    third = Trainer(tiny(run_dir, 200))
    third.close()


def test_log_std_max_schedule_is_the_branch_recipe_in_one_run(tmp_path):
    """log_std_max_schedule {N: L}: from env step N on the actor's log σ is capped at L, in
    acting and in the exported policy; a run with it ends where a run stopped at N and
    branched (init_from) with sdac.log_std_max = L ends, and a resumed run follows it."""
    round_steps = 4 * 50
    sched = {2 * round_steps: -5.0}                  # fast preset: log σ starts at -3
    one = Trainer(tiny(tmp_path / 'one', 4 * round_steps, resume=False,
                       log_std_max_schedule=sched))
    assert one.agent.actor.log_std_max == 2.0        # before N: sdac.log_std_max
    rows = run(one)
    assert one.agent.actor.log_std_max == -5.0
    assert rows[0]['log_std/mean'] > -3.5 and rows[-1]['log_std/mean'] == pytest.approx(-5.0)
    from sdac_ros.agent import Policy
    exported = Policy.from_bytes(one.policy_bytes()).tensors()['policy.log_std_bounds']
    assert float(exported[1]) == -5.0
    # the same by hand: stop at N, branch with the lower cap
    run(Trainer(tiny(tmp_path / 'src', 2 * round_steps, resume=False)))
    cfg = tiny(tmp_path / 'br', 4 * round_steps, init_from=str(tmp_path / 'src'))
    cfg.sdac.update(log_std_max=-5.0, init_log_std=-5.0)
    branch = Trainer(cfg)
    run(branch)
    torch.testing.assert_close(actor_params(one), actor_params(branch), rtol=1e-5, atol=1e-6)
    # a resumed run applies the cap of its step count before it acts
    again = Trainer(tiny(tmp_path / 'one', 5 * round_steps, log_std_max_schedule=sched))
    assert again.steps == 4 * round_steps and again.agent.actor.log_std_max == -5.0
    again.close()
    from sdac_ros.training.ship import ship                    # the card names the schedule
    ship(tmp_path / 'one', tmp_path / 'card', episodes=1, heldout_seeds=())
    assert 'log σ ≤ -5 from 400 steps' in (tmp_path / 'card' / 'mini_cheetah.md').read_text()


def test_bad_log_std_max_schedule_is_named(tmp_path):
    # YAML / JSON keys may be strings of integers (train_node's mapping parameter)
    assert TrainConfig(log_std_max_schedule={'400': -4, 200: -3.5}).log_std_max_schedule \
        == {200: -3.5, 400: -4.0}
    for bad in ([[400, -4.0]], {-1: -4.0}, {'x': -4.0}, {1.5: -4.0}, {400: 'low'},
                {400: float('nan')}):
        with pytest.raises(ValueError, match='log_std_max_schedule'):
            TrainConfig(log_std_max_schedule=bad)
    with pytest.raises(ValueError, match='log_std_min'):
        Trainer(tiny(tmp_path / 'low', 400, log_std_max_schedule={200: -30.0}))


def test_assist_is_removed_on_schedule_and_a_resumed_run_follows_it(tmp_path):
    """task.assist_anneal_steps A: each round runs at s = max(0, 1 − steps/A) (logged as
    assist_scale), and a run stopped halfway and resumed ends where the straight one does."""
    round_steps = 4 * 50
    task = {'episode_length': 50, 'assist_gains': [40.0, 4.0], 'assist_anneal_steps': 400}

    def cfg(d, total, resume):
        c = tiny(tmp_path / d, total, resume=resume)
        c.task = dict(task)
        return c

    straight = Trainer(cfg('a', 4 * round_steps, False))
    rows = run(straight)
    assert [r['assist_scale'] for r in rows] == [1.0, 0.5, 0.0, 0.0]
    run(Trainer(cfg('b', 2 * round_steps, False)))
    resumed = Trainer(cfg('b', 4 * round_steps, True))
    rows_b = run(resumed)
    assert [r['assist_scale'] for r in rows_b] == [0.0, 0.0]
    torch.testing.assert_close(actor_params(resumed), actor_params(straight),
                               rtol=1e-5, atol=1e-6)
    plain = Trainer(tiny(tmp_path / 'c', round_steps, resume=False))
    assert 'assist_scale' not in run(plain)[0]


def test_gated_assist_goes_down_only_while_the_fleet_stays_up(tmp_path, monkeypatch):
    """task.assist_fall_target f: after a round in which at most f of the episodes fell s
    drops by Δ = round steps / A, after one with more falls it rises by Δ; s is part of the
    checkpoint, so a resumed run goes on from it."""
    from sdac_ros.task import TaskConfig
    cfg = TaskConfig(assist_gains=(40.0, 4.0), assist_anneal_steps=800, assist_fall_target=0.1)
    assert cfg.next_assist_scale(1.0, 200, 0.0) == 0.75
    assert cfg.next_assist_scale(0.5, 200, 0.5) == 0.75
    assert cfg.next_assist_scale(0.1, 200, 0.1) == 0.0 and cfg.next_assist_scale(1.0, 200, 1) == 1
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match='assist_fall_target'):
            TaskConfig(assist_fall_target=bad)
    with pytest.raises(ValueError, match='needs assist_anneal_steps'):
        TaskConfig(assist_gains=(1.0, 0.0), assist_fall_target=0.1)
    task = {'episode_length': 50, 'assist_gains': [40.0, 4.0], 'assist_anneal_steps': 800,
            'assist_fall_target': 0.1}

    def trainer(total, resume):
        c = tiny(tmp_path / 'g', total, resume=resume)
        c.task = dict(task)
        return Trainer(c)

    rows = run(trainer(3 * 200, False))
    assert [r['assist_scale'] for r in rows] == [1.0, 0.75, 0.5]    # nobody falls: down
    resumed = trainer(4 * 200, True)
    assert resumed.assist_scale == 0.25
    # a round where the whole fleet falls raises s again
    force_falls(monkeypatch, resumed, True)
    assert [r['assist_scale'] for r in run(resumed)] == [0.25]
    assert resumed.assist_scale == 0.5


def test_command_curriculum_widens_the_commands_and_a_resumed_run_follows_it(tmp_path,
                                                                           monkeypatch):
    """task.command_curriculum_steps T: each round draws its commands times c = c₀ + (1 − c₀)·
    min(1, steps/T) (logged as command_scale); the gated schedule raises c only after a round
    in which at most the target share fell, and c is part of the checkpoint."""
    from sdac_ros.task import TaskConfig
    round_steps = 4 * 50
    linear = {'episode_length': 50, 'command_curriculum_steps': 400,
              'command_curriculum_start': 0.5}
    seen = []

    def trainer(d, total, resume, task):
        c = tiny(tmp_path / d, total, resume=resume)
        c.task = dict(task)
        t = Trainer(c)
        real_reset = t.env.reset

        def reset(seed=None):      # the commands each round's episodes got
            obs = real_reset(seed)
            seen.append(t.env.commands.copy())
            return obs
        monkeypatch.setattr(t.env, 'reset', reset)
        return t

    rows = run(trainer('a', 4 * round_steps, False, linear))
    assert [r['command_scale'] for r in rows] == [0.5, 0.75, 1.0, 1.0]
    from sim_bridge.robot import load_robot
    vx_lo, vx_hi = load_robot('mini_cheetah').command_ranges['vx']
    for scale, cmd in zip([0.5, 0.75, 1.0, 1.0], seen):
        assert np.all(cmd[:, 0] >= scale * vx_lo - 1e-12)
        assert np.all(cmd[:, 0] <= scale * vx_hi + 1e-12)
    assert np.abs(seen[0][:, 0]).max() > 0.0
    # the same seeds at full scale draw the commands divided by the scale (a pure rescaling)
    plain_rows = run(trainer('full', round_steps, False, {'episode_length': 50}))
    assert 'command_scale' not in plain_rows[0]
    np.testing.assert_allclose(seen[0], 0.5 * seen[-1])
    # gated: up by Δ = (1 − c₀)·round_steps/T while nobody falls, held when the fleet falls
    cfg = TaskConfig(command_curriculum_steps=800, command_curriculum_start=0.2,
                     command_curriculum_fall_target=0.1)
    assert cfg.next_command_scale(0.2, 200, 0.0) == pytest.approx(0.4)
    assert cfg.next_command_scale(0.4, 200, 0.5) == 0.4
    assert cfg.next_command_scale(0.9, 200, 0.1) == 1.0
    gated = {'episode_length': 50, 'command_curriculum_steps': 800,
             'command_curriculum_start': 0.2, 'command_curriculum_fall_target': 0.1}
    rows = run(force_falls(monkeypatch, trainer('g', 2 * round_steps, False, gated), False))
    assert [r['command_scale'] for r in rows] == pytest.approx([0.2, 0.4])
    resumed = trainer('g', 3 * round_steps, True, gated)
    assert resumed.command_scale == pytest.approx(0.6)
    force_falls(monkeypatch, resumed, True)
    assert [r['command_scale'] for r in run(resumed)] == pytest.approx([0.6])
    assert resumed.command_scale == pytest.approx(0.6)
    # the evaluation scores the full ranges
    assert TaskConfig(**gated).for_evaluation().command_curriculum_steps == 0


def test_command_curriculum_bad_settings_raise():
    from sdac_ros.task import TaskConfig
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match='command_curriculum_steps'):
            TaskConfig(command_curriculum_steps=bad)
    for bad in (0.0, -0.5, 1.5, float('nan')):
        with pytest.raises(ValueError, match='command_curriculum_start'):
            TaskConfig(command_curriculum_steps=10, command_curriculum_start=bad)
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match='command_curriculum_fall_target'):
            TaskConfig(command_curriculum_steps=10, command_curriculum_fall_target=bad)
    with pytest.raises(ValueError, match='needs command_curriculum_steps'):
        TaskConfig(command_curriculum_fall_target=0.1)


def test_explorers_act_with_a_wider_noise_and_their_falls_are_counted_apart(tmp_path,
                                                                           monkeypatch):
    """TrainConfig.explorers k: the fleet's last k robots act with σ_b = σ·e^Δ and store that
    distribution's log μ(a|s); fall_rate counts the policy's robots, fall_rate/explorers the
    rest."""
    from sdac_ros.agent.networks import squashed_log_prob
    t = Trainer(tiny(tmp_path / 'x', 2 * 4 * 50, resume=False, explorers=2,
                     explorer_log_std_offset=1.0))
    # the agent's sampling: per-row spread e^Δ wider, log μ of the wider distribution
    agent = t.agent
    agent.total_steps = agent.cfg.random_start_steps          # past the uniform start
    obs = np.random.default_rng(0).standard_normal((4000, t.env.obs_dim)).astype(np.float32)
    offset = np.r_[np.zeros(2000), np.ones(2000)]
    a, logp = agent.act(obs, log_std_offset=offset)
    with torch.no_grad():
        mean, log_std = agent.actor.dist_params(agent.normalizer.normalize(torch.as_tensor(obs)))
        u = torch.atanh(torch.as_tensor(a, dtype=torch.float64).clamp(-0.999999, 0.999999))
        z = ((u - mean) / torch.exp(log_std)).numpy()
        expect = squashed_log_prob(u.float(), mean, log_std + torch.as_tensor(
            offset, dtype=torch.float32)[:, None]).numpy()
    assert z[:2000].std() == pytest.approx(1.0, rel=0.05)
    assert z[2000:].std() == pytest.approx(np.e, rel=0.05)
    np.testing.assert_allclose(logp, expect, rtol=1e-4, atol=1e-3)
    a0, _ = agent.act(obs[:3], deterministic=True, log_std_offset=np.ones(3))
    np.testing.assert_array_equal(a0, agent.act(obs[:3], deterministic=True)[0])
    for bad in (np.ones(2), -np.ones(3), np.array([0.0, np.nan, 1.0])):
        with pytest.raises(ValueError, match='log_std_offset'):
            agent.act(obs[:3], log_std_offset=bad)
    # the trainer passes Δ for its last two robots and logs their falls apart
    agent.total_steps = 0
    seen = []
    real_act = agent.act

    def act(o, deterministic=False, log_std_offset=None, mean_push=None):
        assert mean_push is None                 # explorer_push off
        if not deterministic:
            seen.append(None if log_std_offset is None else np.array(log_std_offset))
        return real_act(o, deterministic=deterministic, log_std_offset=log_std_offset)
    monkeypatch.setattr(agent, 'act', act)
    # only the explorers fall
    rows = run(force_falls(monkeypatch, t, [False, False, True, True]))
    assert seen and all(s is not None and list(s) == [0, 0, 1, 1] for s in seen)
    assert [r['fall_rate'] for r in rows] == [0.0, 0.0]
    assert [r['fall_rate/explorers'] for r in rows] == [1.0, 1.0]


def test_explorers_bad_settings_raise(tmp_path):
    for bad in (-1, 4, 1.5, True):
        with pytest.raises(ValueError, match='explorers'):
            tiny(tmp_path, 10, explorers=bad)
    for bad in (-0.5, float('nan'), float('inf'), 'wide', True):
        with pytest.raises(ValueError, match='explorer_log_std_offset'):
            tiny(tmp_path, 10, explorers=1, explorer_log_std_offset=bad)
    with pytest.raises(ValueError, match='collector: local'):
        tiny(tmp_path, 10, explorers=1, collector='topic')
    for bad in ('skip', None, True):
        with pytest.raises(ValueError, match='explorer_states'):
            tiny(tmp_path, 10, explorers=1, explorer_states=bad)


def test_explorer_states_drop_takes_the_policy_step_on_the_policy_robots(tmp_path):
    """explorer_states 'drop': the agent's policy step uses the first num_envs − k streams
    (one stream per robot), also after a resume; 'keep' and no explorers use every stream."""
    t = Trainer(tiny(tmp_path / 'd', 4 * 50, resume=False, explorers=1,
                     explorer_states='drop'))
    assert t.agent.policy_streams.tolist() == [True, True, True, False]
    run(t)
    t = Trainer(tiny(tmp_path / 'd', 2 * 4 * 50, resume=True, explorers=1,
                     explorer_states='drop'))
    assert t.steps > 0 and t.agent.policy_streams.tolist() == [True, True, True, False]
    t.close()
    for over in (dict(explorers=1), dict(explorer_states='drop')):
        t = Trainer(tiny(tmp_path / str(len(over)) / next(iter(over)), 10, resume=False,
                         **over))
        assert t.agent.policy_streams is None
        t.close()


def test_step_check_runs_both_policies_on_one_seeded_rollout_per_update(tmp_path):
    """step_check_robots: the trainer hands the agent a StepCheck and seeds it per update (a
    pure function of seed and update count); the policy steps log its verdicts."""
    from sdac_ros.training.step_check import StepCheck

    t = Trainer(tiny(tmp_path / 'c', 4 * 50 * 3, resume=False, step_check_robots=2,
                     step_check_steps=10, step_check_noise=1.0))
    check = t.agent.step_check
    assert isinstance(check, StepCheck) and (check.robots, check.steps) == (2, 10)
    seeds = []
    inner = t.agent.update

    def update(**kw):
        seeds.append(check.seed)
        calls = check.calls
        stats = inner(**kw)
        assert check.calls == calls + (2 if stats['step/none'] == 0.0 else 0)
        return stats
    t.agent.update = update
    rows = run(t)
    assert len(seeds) >= 2 and len(set(seeds)) == len(seeds)
    assert any(r.get('step_check/falls_new', float('nan')) >= 0 for r in rows)
    assert all(0 <= r['round/vetoed'] <= r['round/trust_region'] + r['round/recovery']
               for r in rows if 'round/vetoed' in r)
    t2 = Trainer(tiny(tmp_path / 'c2', 10, resume=False, step_check_robots=2,
                      step_check_steps=10))
    t2.updates = 0
    t2._seed_step_check()
    first = t2.agent.step_check.seed
    t2.close()
    t2 = Trainer(tiny(tmp_path / 'c3', 10, resume=False, step_check_robots=2,
                      step_check_steps=10))
    t2._seed_step_check()
    assert t2.agent.step_check.seed == first == seeds[0]
    t2.close()
    t = Trainer(tiny(tmp_path / 'off', 10, resume=False))
    assert t.agent.step_check is None
    t.close()


def test_step_check_counts_falls_of_the_same_rollout_and_bad_settings_raise(tmp_path,
                                                                           monkeypatch):
    """StepCheck: a seeded rollout gives the same count twice; a robot counts once it fell."""
    from sdac_ros.agent import SDAC, SDACConfig
    from sdac_ros.training.step_check import StepCheck

    from sdac_ros.task import LocomotionEnv

    check = StepCheck('mini_cheetah', {'episode_length': 50}, robots=3, steps=30, noise=1.0)
    env = LocomotionEnv('mini_cheetah', num_envs=1)
    obs_dim, act_dim = env.obs_dim, env.act_dim
    env.close()
    agent = SDAC(obs_dim, act_dim, 3,
                 SDACConfig(actor_hidden=(16, 16), critic_hidden=(16, 16), init_log_std=0.5,
                            random_start_steps=0, cost_limits=(0.025, 0.025, 0.4)))
    check.seed = 11
    first = check(agent)
    assert 0 <= first <= 3 and check(agent) == first and check.calls == 2
    falls = []
    real_step = LocomotionEnv.step

    def step(self, actions):        # robot 1 falls at the fifth step
        res = real_step(self, actions)
        falls.append(1)
        res.info['fallen'][:] = [False, len(falls) == 5, False]
        return res
    monkeypatch.setattr(LocomotionEnv, 'step', step)
    assert check(agent) == 1
    for bad in (dict(step_check_robots=-1), dict(step_check_robots=1.5),
                dict(step_check_steps=0), dict(step_check_robots=True)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            tiny(tmp_path, 10, **bad)
    for bad in (-1.0, float('nan'), 'x', True):
        with pytest.raises(ValueError, match='step_check_noise'):
            tiny(tmp_path, 10, step_check_noise=bad)
    with pytest.raises(ValueError, match='robots'):
        StepCheck('mini_cheetah', {}, robots=0, steps=5)


def test_explorer_push_moves_the_explorers_mean_along_the_reward_ascent(tmp_path, monkeypatch):
    """explorer_push η: the explorers' pre-tanh mean moves by η along the unit ascent of the
    reward critics' mean, log μ is the shifted distribution's, and the other robots (and
    deterministic actions) are untouched."""
    from sdac_ros.agent.networks import squashed_log_prob
    t = Trainer(tiny(tmp_path / 'p', 2 * 4 * 50, resume=False, explorers=2,
                     explorer_log_std_offset=0.0, explorer_push=0.05))
    agent = t.agent
    agent.total_steps = agent.cfg.random_start_steps          # past the uniform start
    obs = np.random.default_rng(1).standard_normal((6, t.env.obs_dim)).astype(np.float32)
    push = np.r_[np.zeros(3), 0.05 * np.ones(3)]
    state = agent._gen.get_state()
    a_plain, _ = agent.act(obs)
    agent._gen.set_state(state)                               # the same noise z
    a_push, logp = agent.act(obs, mean_push=push)
    o = agent.normalizer.normalize(torch.as_tensor(obs))
    mean, log_std = agent.actor.dist_params(o)
    u = mean.detach().clone().requires_grad_(True)
    (g,) = torch.autograd.grad(agent.critics(o, torch.tanh(u))[0].mean(dim=(0, 2)).sum(), u)
    g_hat = g / g.norm(dim=1, keepdim=True)
    shift = (torch.atanh(torch.as_tensor(a_push, dtype=torch.float64))
             - torch.atanh(torch.as_tensor(a_plain, dtype=torch.float64))).float()
    np.testing.assert_allclose(shift[:3].numpy(), 0.0, atol=1e-5)
    np.testing.assert_allclose(shift[3:].numpy(), 0.05 * g_hat[3:].detach().numpy(),
                               atol=2e-4)
    with torch.no_grad():
        u_st = torch.atanh(torch.as_tensor(a_push).clamp(-1 + 1e-6, 1 - 1e-6))
        expect = squashed_log_prob(u_st, mean + torch.as_tensor(push, dtype=torch.float32)
                                   [:, None] * g_hat, log_std)
    np.testing.assert_allclose(logp, expect.numpy(), rtol=1e-4, atol=1e-3)
    np.testing.assert_array_equal(agent.act(obs, deterministic=True, mean_push=push)[0],
                                  agent.act(obs, deterministic=True)[0])
    for bad in (np.ones(2), -np.ones(6)):
        with pytest.raises(ValueError, match='mean_push'):
            agent.act(obs, mean_push=bad)
    # the trainer passes η for its last two robots
    agent.total_steps = 0
    seen = []
    real_act = agent.act

    def act(o, deterministic=False, log_std_offset=None, mean_push=None):
        if not deterministic:
            seen.append(np.array(mean_push))
        return real_act(o, deterministic=deterministic, log_std_offset=log_std_offset,
                        mean_push=mean_push)
    monkeypatch.setattr(agent, 'act', act)
    run(t)
    assert seen and all(list(s) == [0, 0, 0.05, 0.05] for s in seen)
    for bad in (-0.1, float('nan'), 'x', True):
        with pytest.raises(ValueError, match='explorer_push'):
            tiny(tmp_path, 10, explorers=1, explorer_push=bad)
    with pytest.raises(ValueError, match='explorer_push needs explorers'):
        tiny(tmp_path, 10, explorer_push=0.1)


def _fake_eval(rms, fall):
    from sdac_ros.training import evaluate as ev
    return ev.EvalResult(episodes=2, steps=50, mean_return=-1.0, rms_vx=rms, rms_wz=0.1,
                         cost_rates=[0.0, 0.0, 0.1], cost_limits=[0.025, 0.025, 0.4],
                         cost_names=['tilt', 'com_height', 'contact_timing'], fall_rate=fall)


def test_rollback_unsafe_puts_the_last_safe_actor_back(tmp_path, monkeypatch):
    """rollback_unsafe: every evaluation runs on the confirm seeds too; a safe one keeps the
    actor as the last safe one, one that falls on any seed gets that actor back (critics and
    replay untouched); before any safe actor nothing happens."""
    from sdac_ros.training import evaluate as ev
    from sdac_ros.training import trainer as tr

    plan = iter([                      # (seed, fall rate) per call, in order
        (tr.EVAL_SEED, 0.1), (CONFIRM_SEED, 0.0),     # unsafe, no safe actor yet: kept
        (tr.EVAL_SEED, 0.0), (CONFIRM_SEED, 0.0),     # safe: the last safe actor
        (tr.EVAL_SEED, 0.0), (CONFIRM_SEED, 0.05),    # falls on the confirm seed: rollback
        (tr.EVAL_SEED, 0.1), (CONFIRM_SEED, 0.0),     # falls on the evaluation seed: rollback
    ])

    def evaluate(act, robot, episodes, seed, task_overrides, num_threads):
        want, fall = next(plan)
        assert seed == want
        return _fake_eval(0.9, fall)

    monkeypatch.setattr(ev, 'evaluate', evaluate)
    t = Trainer(tiny(tmp_path / 'r', 4 * 50 * 2, resume=False, eval_every=10**9,
                     rollback_unsafe=True))
    run(t)                                              # trained: updates have moved the actor
    path = tmp_path / 'r' / tr.LAST_SAFE_POLICY

    def perturb():
        with torch.no_grad():
            for p in t.agent.actor.parameters():
                p.add_(0.01 * torch.randn_like(p))
        return actor_params(t)

    before = perturb()
    t.steps = 100
    d = t.run_evaluation()
    assert d['rolled_back'] is False and 'rollback_steps' not in d and not path.exists()
    assert torch.equal(actor_params(t), before)
    t.steps = 200
    d = t.run_evaluation()
    safe = actor_params(t)
    assert d['rolled_back'] is False and d['rollback_steps'] == 200 and path.is_file()
    critics = torch.nn.utils.parameters_to_vector(t.agent.critics.parameters()).clone()
    replay = len(t.agent.replay)
    for steps in (300, 400):
        moved = perturb()
        assert not torch.equal(moved, safe)
        t.steps = steps
        d = t.run_evaluation()
        assert d['rolled_back'] is True and d['rollback_steps'] == 200
        assert torch.equal(actor_params(t), safe)
    assert torch.equal(torch.nn.utils.parameters_to_vector(t.agent.critics.parameters()),
                       critics)
    assert len(t.agent.replay) == replay
    with open(tmp_path / 'r' / 'eval.csv') as f:
        rows = list(csv.DictReader(f))
    assert [r['rolled_back'] for r in rows] == ['False', 'False', 'True', 'True']
    assert [r['confirm_fall_rate'] for r in rows] == ['0.0', '0.0', '0.05', '0.0']
    t.close()


def test_rollback_backtrack_keeps_the_first_safe_point_toward_the_last_safe_actor(
        tmp_path, monkeypatch):
    """rollback_backtrack n: an unsafe actor θ is not thrown away at once; θ_s + β(θ − θ_s)
    for β = 1/2, 1/4, … is evaluated on every seed, and the first safe one within the margin
    becomes the actor, the last safe one, a best-policy and a candidate; if none is, θ_s
    comes back."""
    from sdac_ros.agent import Policy
    from sdac_ros.training import evaluate as ev
    from sdac_ros.training import trainer as tr

    ref = {}

    def distance():          # ‖θ − θ_s‖ / ‖Δ‖ of the actor being evaluated
        return float((actor_params(t) - ref['safe']).norm() / ref['delta'].norm())

    def evaluate(act, robot, episodes, seed, task_overrides, num_threads):
        if 'safe' not in ref:
            return _fake_eval(0.5, 0.0)
        d = distance()
        evaluate.calls.append((seed, round(d, 3)))
        return _fake_eval(ref['rms'](d), 0.1 if d > ref['falls_past'] else 0.0)

    evaluate.calls = []
    monkeypatch.setattr(ev, 'evaluate', evaluate)

    def trainer(name, **kw):
        t = Trainer(tiny(tmp_path / name, 0, resume=False, eval_every=10**9,
                         rollback_unsafe=True, rollback_backtrack=3, **kw))
        ref.pop('safe', None)
        t.steps = 100
        assert t.run_evaluation()['rollback_kept'] is True       # θ_s, score 0.5
        ref['safe'] = actor_params(t)
        torch.manual_seed(0)
        with torch.no_grad():
            for p in t.agent.actor.parameters():
                p.add_(0.01 * torch.randn_like(p))
        ref['delta'] = actor_params(t) - ref['safe']
        t.steps = 200
        return t

    # falls beyond 0.3 of the way; the further, the faster: β = 1/4 is kept
    ref.update(rms=lambda d: 0.5 - 0.1 * d, falls_past=0.3)
    t = trainer('b')
    d = t.run_evaluation()
    assert d['rolled_back'] is False and d['rollback_kept'] is True
    assert d['backtrack_beta'] == 0.25 and d['rollback_steps'] == 200
    assert d['backtrack_score'] == pytest.approx(0.475, abs=1e-4)
    assert d['rollback_score'] == pytest.approx(0.4)        # the evaluated actor's own
    # β = 1/2 fails on the evaluation seed and is not run on the confirm seed
    assert [s for s, _ in evaluate.calls] == [tr.EVAL_SEED, CONFIRM_SEED, tr.EVAL_SEED,
                                              tr.EVAL_SEED, CONFIRM_SEED]
    assert [x for _, x in evaluate.calls] == pytest.approx([1, 1, 0.5, 0.25, 0.25], abs=1e-3)
    assert torch.allclose(actor_params(t), ref['safe'] + 0.25 * ref['delta'], atol=1e-6)
    for f in (tr.LAST_SAFE_POLICY, 'best_policy.safetensors',
              'candidates/policy_000000200_b250.safetensors'):
        saved = Policy.from_file(tmp_path / 'b' / f).tensors()
        assert torch.equal(torch.nn.utils.parameters_to_vector(
            [saved[f'actor.{k}'] for k in t.agent.actor.state_dict()]), actor_params(t)), f
    assert d['saved_best'] is True and d['best_score'] == d['backtrack_score']
    assert t.history[-1]['backtrack_score'] == d['backtrack_score']   # the margin's reference
    t.close()
    # every point falls: θ_s comes back, after the n tries
    ref.update(falls_past=0.1)
    evaluate.calls = []
    t = trainer('n')
    d = t.run_evaluation()
    assert d['rolled_back'] is True and d['backtrack_beta'] == 0.0
    assert [x for _, x in evaluate.calls] == pytest.approx([1, 1, 0.5, 0.25, 0.125], abs=1e-3)
    assert torch.equal(actor_params(t), ref['safe'])
    t.close()
    # safe points slower than the best kept one + margin are not kept either
    ref.update(rms=lambda d: 0.5 + 0.2 * (1 - d), falls_past=0.6)
    t = trainer('m', rollback_margin=0.01)
    d = t.run_evaluation()
    assert d['rolled_back'] is True and d['backtrack_beta'] == 0.0
    assert torch.equal(actor_params(t), ref['safe'])
    t.close()
    for bad in (-1, 21, 1.5, True):
        with pytest.raises(ValueError, match='rollback_backtrack must be'):
            tiny(tmp_path, 10, eval_every=100, rollback_unsafe=True, rollback_backtrack=bad)
    with pytest.raises(ValueError, match='rollback_backtrack needs rollback_unsafe'):
        tiny(tmp_path, 10, eval_every=100, rollback_backtrack=2)


def test_rollback_noise_falls_compares_noisy_falls_with_the_last_safe_actor(tmp_path,
                                                                          monkeypatch):
    """rollback_noise_falls n: an actor that passes the deterministic judgement is run with
    its own noise on every seed, after the last safe actor with the same draws (fresh ones
    at each evaluation), and kept only if it falls in at most n more episodes; backtrack
    points are judged the same way."""
    from sdac_ros.training import evaluate as ev
    from sdac_ros.training import trainer as tr

    calls, noisy_falls, det_falls = [], [], []

    def evaluate(act, robot, episodes, seed, task_overrides, num_threads):
        o = np.zeros((1, t.agent.obs_dim), np.float32)
        noisy = not np.array_equal(act(o), act(o))          # draws differ only under noise
        calls.append((seed, noisy))
        if noisy:                                             # per-seed fall rate, 2 episodes
            return _fake_eval(0.5, noisy_falls.pop(0))
        return _fake_eval(0.5, det_falls.pop(0) if det_falls else 0.0)

    monkeypatch.setattr(ev, 'evaluate', evaluate)
    t = Trainer(tiny(tmp_path / 'r', 0, resume=False, eval_every=10**9, rollback_unsafe=True,
                     rollback_noise_falls=0))

    def judge(steps, noisy, det=()):
        with torch.no_grad():
            for p in t.agent.actor.parameters():
                p.add_(0.01 * torch.randn_like(p))
        calls.clear()
        noisy_falls[:] = noisy
        det_falls[:] = det
        t.steps = steps
        d = t.run_evaluation()
        assert not noisy_falls                                # every planned draw was used
        return d

    both = [(tr.EVAL_SEED, False), (CONFIRM_SEED, False), (tr.EVAL_SEED, True),
            (CONFIRM_SEED, True)]
    noisy = [(tr.EVAL_SEED, True), (CONFIRM_SEED, True)]
    d = judge(100, [0.5, 0.5])           # no safe actor yet: the first safe one is kept
    assert d['rollback_kept'] and d['noise_falls'] == 2 and 'noise_ref_falls' not in d
    assert calls == both
    # then the last safe actor runs first on the same draws: (its falls, the candidate's)
    d = judge(200, [0.5, 0.5, 1.0, 0.0])     # 2 <= 2 + 0: kept
    assert d['rollback_kept'] and (d['noise_falls'], d['noise_ref_falls']) == (2, 2)
    assert calls == both + noisy
    safe = actor_params(t)
    d = judge(300, [0.5, 0.0, 1.0, 0.0])     # 2 > 1: rolled back
    assert d['rolled_back'] and (d['noise_falls'], d['noise_ref_falls']) == (2, 1)
    assert torch.equal(actor_params(t), safe)
    d = judge(400, [], det=[0.5])        # falls deterministically: no noisy run at all
    assert d['rolled_back'] and 'noise_falls' not in d
    assert calls == both[:2]
    d = judge(500, [1.0, 1.0, 1.0, 0.5])     # the anchor measured afresh: 3 <= 4, kept
    assert d['rollback_kept'] and (d['noise_falls'], d['noise_ref_falls']) == (3, 4)
    # the noise: the same draws for every policy in one evaluation, fresh ones in the next
    seen = []
    monkeypatch.setattr(ev, 'evaluate', lambda act, **kw: seen.append(
        act(np.zeros((3, t.agent.obs_dim), np.float32))) or _fake_eval(0.5, 0.0))
    tensors = t.agent.export_policy()
    for seed, draw in ((7, 1), (7, 1), (7, 2), (8, 1)):
        t._evaluate(seed, noisy=tensors, draw=draw)
    assert np.array_equal(seen[0], seen[1])
    assert not np.array_equal(seen[0], seen[2]) and not np.array_equal(seen[0], seen[3])
    monkeypatch.setattr(ev, 'evaluate', evaluate)
    t.close()
    # from an init policy: that actor is the anchor of the first evaluation
    t = Trainer(tiny(tmp_path / 'i', 0, resume=False, eval_every=10**9, rollback_unsafe=True,
                     rollback_noise_falls=0, init_policy=str(tmp_path / 'r' /
                                                             tr.LAST_SAFE_POLICY)))
    d = judge(100, [0.5, 0.0, 0.5, 0.5])     # anchor 1, candidate 2: rolled back
    assert d['rolled_back'] and (d['noise_falls'], d['noise_ref_falls']) == (2, 1)
    assert calls == both + noisy
    t.close()
    # with backtracking: each point passes the deterministic check, then the noisy one
    t = Trainer(tiny(tmp_path / 'b', 0, resume=False, eval_every=10**9, rollback_unsafe=True,
                     rollback_noise_falls=1, rollback_backtrack=2))
    judge(100, [0.5, 0.0])
    d = judge(200, [0.5, 0.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5])   # anchor 1; θ 4, β 1/2 3 > 2
    assert d['backtrack_beta'] == 0.25 and d['backtrack_noise_falls'] == 2    # β 1/4: 2
    assert (d['noise_falls'], d['noise_ref_falls']) == (4, 1)
    # θ falls deterministically: the anchor is measured before the first point
    d = judge(300, [0.5, 0.5, 1.0, 1.0, 1.0, 0.5], det=[0.5])    # anchor 2; 4 > 3; 3 kept
    assert d['backtrack_beta'] == 0.25 and d['backtrack_noise_falls'] == 3
    assert d['noise_ref_falls'] == 2 and 'noise_falls' not in d
    assert calls == both[:2] + noisy + both + both
    t.close()
    for bad in (-1, 1.5, True, 'x'):
        with pytest.raises(ValueError, match='rollback_noise_falls must be'):
            tiny(tmp_path, 10, eval_every=100, rollback_unsafe=True, rollback_noise_falls=bad)
    with pytest.raises(ValueError, match='rollback_noise_falls needs rollback_unsafe'):
        tiny(tmp_path, 10, eval_every=100, rollback_noise_falls=0)


def test_rollback_unsafe_starts_from_the_init_policy_and_resumes_exactly(tmp_path,
                                                                         monkeypatch):
    """With init_policy (or init_from) the warm start's actor is the first safe one; a run
    with rollbacks that is interrupted and resumed ends where the uninterrupted run ends."""
    from sdac_ros.agent import Policy
    from sdac_ros.training import evaluate as ev
    from sdac_ros.training import trainer as tr

    source = Trainer(tiny(tmp_path / 'src', 4 * 50, resume=False))
    run(source)
    pol_path = tmp_path / 'policy.safetensors'
    pol_path.write_bytes(source.policy_bytes())
    start = actor_params(source)

    calls = []

    def evaluate(act, robot, episodes, seed, task_overrides, num_threads):
        calls.append(seed)
        # deterministic verdicts: every second evaluation falls on the confirmation seed
        fall = 0.1 if seed == CONFIRM_SEED and len(calls) % 4 == 0 else 0.0
        return _fake_eval(0.9, fall)

    monkeypatch.setattr(ev, 'evaluate', evaluate)
    total = 4 * 50 * 6

    def cfg(name, steps, resume):
        return tiny(tmp_path / name, steps, resume=resume, eval_every=200,
                    init_policy=str(pol_path), rollback_unsafe=True)

    t = Trainer(cfg('a', 0, False))
    last = Policy.from_file(tmp_path / 'a' / tr.LAST_SAFE_POLICY)
    assert last.info['steps'] == 0
    assert torch.equal(torch.nn.utils.parameters_to_vector(
        [last.tensors()[f'actor.{k}'] for k in t.agent.actor.state_dict()]), start)
    t.close()
    # a branch of another run's checkpoint starts from that actor as its first safe one
    t = Trainer(tiny(tmp_path / 'branch', 0, resume=False, eval_every=200,
                     init_from=str(tmp_path / 'src'), rollback_unsafe=True))
    branch = Policy.from_file(tmp_path / 'branch' / tr.LAST_SAFE_POLICY)
    assert torch.equal(torch.nn.utils.parameters_to_vector(
        [branch.tensors()[f'actor.{k}'] for k in t.agent.actor.state_dict()]), start)
    t.close()
    calls.clear()
    straight = Trainer(cfg('b', total, False))
    rows = run(straight)
    evals = [r['eval'] for r in rows if r['eval'] is not None]
    assert [e['rolled_back'] for e in evals] == [False, True] * 3
    calls.clear()
    run(Trainer(cfg('c', total // 2, False)))      # the verdicts go on counting: the same
    resumed = Trainer(cfg('c', total, True))
    run(resumed)
    assert resumed.steps == straight.steps
    assert torch.equal(actor_params(resumed), actor_params(straight))


def test_rollback_unsafe_settings_are_checked(tmp_path):
    for bad in ('yes', 1, None):
        with pytest.raises(ValueError, match='rollback_unsafe must be'):
            tiny(tmp_path, 10, eval_every=100, rollback_unsafe=bad)
    with pytest.raises(ValueError, match='rollback_unsafe needs eval_every'):
        tiny(tmp_path, 10, rollback_unsafe=True)
    with pytest.raises(ValueError, match='rollback_unsafe needs collector: local'):
        tiny(tmp_path, 10, eval_every=100, rollback_unsafe=True, collector='topic')


def test_rollback_margin_keeps_the_actor_near_the_best_kept_one(tmp_path, monkeypatch):
    """rollback_margin m: a safe actor whose mean RMS over the seeds is more than m above the
    best kept one rolls back too; one within m is kept (and the best stays the reference)."""
    from sdac_ros.training import evaluate as ev

    plan = [0.50, 0.56, 0.54, 0.45, 0.48, 0.52]           # the mean over both seeds
    want = [True, False, True, True, True, False]          # kept: ≤ best + 0.05
    scores = iter(plan)

    def evaluate(act, robot, episodes, seed, task_overrides, num_threads):
        if seed == CONFIRM_SEED:
            return _fake_eval(evaluate.score, 0.0)
        evaluate.score = next(scores)
        return _fake_eval(evaluate.score, 0.0)

    monkeypatch.setattr(ev, 'evaluate', evaluate)
    t = Trainer(tiny(tmp_path / 'm', 0, resume=False, eval_every=10**9, rollback_unsafe=True,
                     rollback_margin=0.05))
    kept, params = [], []
    for i, keep in enumerate(want):
        with torch.no_grad():
            for p in t.agent.actor.parameters():
                p.add_(0.01 * torch.randn_like(p))
        moved = actor_params(t)
        t.steps = 100 * (i + 1)
        d = t.run_evaluation()
        kept.append(d['rollback_kept'])
        assert d['rolled_back'] is (not keep)
        assert d['rollback_score'] == pytest.approx(plan[i])
        assert torch.equal(actor_params(t), moved if keep else params[-1])
        params.append(actor_params(t))
    assert kept == want
    t.close()
    # kept scores on other seeds (a resume that names other confirm_seeds) are no reference
    t = Trainer(tiny(tmp_path / 'm2', 0, resume=False, eval_every=10**9, rollback_unsafe=True,
                     rollback_margin=0.05, confirm_seeds=[CONFIRM_SEED]))
    t.history.append({'rollback_kept': True, 'rollback_score': 0.1,
                      'rollback_seeds': [12345, 7, 8]})
    scores = iter([0.50])
    assert t.run_evaluation()['rollback_kept'] is True
    assert t.history[-1]['rollback_seeds'] == [12345, CONFIRM_SEED]
    t.close()
    for bad in (-0.1, float('nan'), 'x', True):
        with pytest.raises(ValueError, match='rollback_margin must be'):
            tiny(tmp_path, 10, eval_every=100, rollback_unsafe=True, rollback_margin=bad)
    with pytest.raises(ValueError, match='rollback_margin needs rollback_unsafe'):
        tiny(tmp_path, 10, eval_every=100, rollback_margin=0.1)
