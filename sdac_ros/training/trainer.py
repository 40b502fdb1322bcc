"""The training loop: SDAC agent + locomotion fleet (or transitions from ROS actors),
periodic evaluation, CSV log and atomic checkpoints with exact resume.

Exact resume: the fleet runs its episodes in lockstep (500 steps, no early termination),
so at an episode boundary the whole environment state is a function of the round seed.
Checkpoints are taken there; a resumed run re-seeds the next round exactly as the
uninterrupted run would, and the agent's checkpoint restores networks, optimisers,
normaliser, replay and RNG states.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import logging
import math
import os
import time
import weakref
from dataclasses import replace
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import torch

from sdac_ros.agent import checkpoint
from sdac_ros.training.config import EVAL_SEED, TrainConfig, log_std_cap

__all__ = ['RunDirInUse', 'Trainer', 'build_sdac_config']

log = logging.getLogger('sdac_ros.training')

CHECKPOINT = 'checkpoint.safetensors'
BEST_CHECKPOINT = 'best_checkpoint.safetensors'   # the full checkpoint at the best policy
LAST_SAFE_POLICY = 'last_safe_policy.safetensors'  # TrainConfig.rollback_unsafe's actor


LOCK = '.lock'           # in the run folder: flock-ed by the trainer using the folder


class RunDirInUse(ValueError):
    """Another process trains in this run folder."""


#: run folders this process holds the lock of: resolved path → [open lock file, holders]
_HELD: dict[str, list] = {}


def _lock_run_dir(run_dir: Path) -> str | None:
    """Take the run folder's lock for this process; returns the key `_unlock_run_dir` needs.

    Two trainers on one folder would overwrite each other's checkpoint and logs, so a second
    *process* gets RunDirInUse (naming the holder's pid). The lock is an flock on
    run_dir/.lock: the kernel drops it when the holder exits, killed or not, so no stale lock
    outlives a crash. Trainers of one process share it (a resume test, a notebook that
    makes a new Trainer before dropping the old one). Without fcntl (not POSIX): no lock.
    """
    try:
        import fcntl
    except ImportError:
        return None
    key = str(run_dir.resolve())
    if key in _HELD:
        _HELD[key][1] += 1
        return key
    f = open(run_dir / LOCK, 'a+')
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.seek(0)
        holder = f.read().strip() or '?'
        f.close()
        raise RunDirInUse(f'{run_dir} is in use by another trainer (pid {holder}): two '
                          'trainers on one run folder would overwrite each other\'s checkpoint; '
                          'stop that one or choose another run_dir') from None
    f.seek(0)
    f.truncate()
    f.write(f'{os.getpid()}\n')
    f.flush()
    _HELD[key] = [f, 1]
    return key


def _unlock_run_dir(key: str | None) -> None:
    held = _HELD.get(key) if key is not None else None
    if held is None:
        return
    held[1] -= 1
    if held[1] == 0:
        del _HELD[key]
        held[0].close()                      # closing the file releases the flock


def build_sdac_config(cfg: TrainConfig, num_costs_limits=None):
    """SDACConfig = preset (config/sdac.yaml, else built-in) + `cfg.sdac` overrides +
    seed/device."""
    from sdac_ros.agent import SDACConfig
    from sim_bridge.paths import config_dir

    presets = config_dir() / 'sdac.yaml'
    base = (SDACConfig.from_yaml(presets, cfg.preset) if presets.is_file()
            else SDACConfig.preset(cfg.preset))
    values = {**base.to_dict(), **cfg.sdac, 'seed': cfg.seed, 'device': cfg.device}
    if num_costs_limits is not None and 'cost_limits' not in cfg.sdac:
        values['cost_limits'] = list(num_costs_limits)
    return SDACConfig.from_dict(values)


def _row_steps(row: dict[str, Any]) -> float:
    try:
        return float(row.get('steps', 0) or 0)
    except ValueError:
        return 0.0


class CsvLog:
    """CSV log; a row with new fields rewrites the (small) file with the wider header."""

    def __init__(self, path: Path, max_steps: int | None = None):
        """max_steps: drop rows logged after this step (a resumed run rewrites them)."""
        self.path = path
        self._rows: list[dict[str, Any]] = []
        self._fields: list[str] = []
        if path.is_file():
            with open(path, newline='') as f:
                reader = csv.DictReader(f)
                self._fields = list(reader.fieldnames or [])
                self._rows = list(reader)
            if max_steps is not None:
                keep = [r for r in self._rows if _row_steps(r) <= max_steps]
                if len(keep) < len(self._rows):
                    self._rows = keep
                    self._rewrite()

    def _rewrite(self) -> None:
        tmp = self.path.with_suffix('.tmp')
        with open(tmp, 'w', newline='') as f:
            w = csv.DictWriter(f, fieldnames=self._fields, extrasaction='ignore')
            w.writeheader()
            w.writerows(self._rows)
        tmp.replace(self.path)

    def write(self, row: dict[str, Any]) -> None:
        flat = {k: v for k, v in row.items() if isinstance(v, (int, float, str, bool))}
        self._rows.append(flat)
        new = [k for k in flat if k not in self._fields]
        if new or not self.path.is_file():
            self._fields += new
            self._rewrite()
        else:
            with open(self.path, 'a', newline='') as f:
                csv.DictWriter(f, fieldnames=self._fields, extrasaction='ignore').writerow(flat)


class Trainer:
    """Owns the agent, the environment (local collector) and the run folder."""

    def __init__(self, cfg: TrainConfig, collector: str | None = None,
                 num_streams: int | None = None):
        from sdac_ros.task import COST_NAMES, LocomotionEnv, TaskConfig, observation_dim
        from sim_bridge.robot import load_robot

        self.cfg = cfg = replace(cfg, collector=collector or cfg.collector)
        torch.set_num_threads(cfg.num_threads)
        self.spec = load_robot(cfg.robot)
        self.task_cfg = TaskConfig(**cfg.task)
        self.run_dir = Path(cfg.run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.env = None
        if cfg.collector == 'local':
            self.env = LocomotionEnv(robot=cfg.robot, num_envs=cfg.num_envs,
                                     config=self.task_cfg, seed=cfg.seed,
                                     num_threads=cfg.num_threads)
            obs_dim, act_dim, num_costs = self.env.obs_dim, self.env.act_dim, self.env.num_costs
            limits = self.env.cost_limits
            streams = cfg.num_envs
        else:
            if self.task_cfg.command_curriculum_steps > 0:
                raise ValueError('task.command_curriculum_steps needs collector: local (in '
                                 'topic mode the sim bridges draw the commands)')
            obs_dim = observation_dim(self.spec.n_joints, self.spec.n_legs)
            act_dim = self.spec.n_joints
            num_costs, limits = 3, self.task_cfg.cost_limits
            streams = num_streams or 16
        self.sdac_cfg = build_sdac_config(cfg, limits)
        #: per-robot Δ added to log σ when acting (TrainConfig.explorers): 0 for the
        #: policy's robots, explorer_log_std_offset for the fleet's last `explorers`
        self._explorer_offset = None
        self._explorer_push = None     # per-robot η of TrainConfig.explorer_push
        if cfg.explorers:
            self._explorer_offset = np.zeros(cfg.num_envs)
            self._explorer_offset[-cfg.explorers:] = cfg.explorer_log_std_offset
            if cfg.explorer_push > 0:
                self._explorer_push = np.zeros(cfg.num_envs)
                self._explorer_push[-cfg.explorers:] = cfg.explorer_push
        self.steps = 0              # environment steps collected (all envs / actors)
        self.updates = 0
        self.rounds = 0             # episode rounds completed (local collector)
        self.steps_since_update = 0
        self.elapsed = 0.0          # training wall time, carried across resumes (s)
        self.history: list[dict] = []   # evaluation results
        self._actor_streams: dict[int, int] = {}
        self.lineage: list[dict] = []   # warm starts this run descends from (init_from)
        self.start_updates = 0          # the update count this run_dir started at (init_from)
        self.assist_scale = 1.0         # training harness s of the gated schedule (task)
        # command curriculum c of the gated schedule (task.command_curriculum_fall_target)
        self.command_scale = self.task_cfg.command_scale(0)
        self._topic_sums = np.zeros(1 + num_costs)   # reward and costs since the last update
        self._topic_count = 0
        self.cost_names = tuple(self.env.cost_names) if self.env is not None else COST_NAMES
        self.cost_limits = tuple(limits)
        self._tb = None
        self._step_check = None          # TrainConfig.step_check_robots (set below)
        self._best_checkpoint_due = False   # set by run_evaluation, written at the round end
        self._unlock = None
        try:
            # from here on the folder is ours: RunDirInUse if another process trains in it;
            # released by close(), or when this Trainer is garbage-collected or Python exits
            self._unlock = weakref.finalize(self, _unlock_run_dir,
                                            _lock_run_dir(self.run_dir))
            self._open_run_dir(obs_dim, act_dim, num_costs, streams)
            if cfg.step_check_robots:
                from sdac_ros.training.step_check import StepCheck
                self._step_check = StepCheck(cfg.robot, cfg.task, cfg.step_check_robots,
                                             cfg.step_check_steps, cfg.step_check_noise,
                                             cfg.num_threads)
                self.agent.set_step_check(self._step_check)
        except BaseException:
            self.close()                       # the fleet's threads and the folder's lock
            raise

    def _open_run_dir(self, obs_dim: int, act_dim: int, num_costs: int, streams: int) -> None:
        """The agent (resumed, warm-started or new) and the logs, from the locked run folder."""
        from sdac_ros.agent import SDAC

        cfg = self.cfg
        for stale in self.run_dir.glob('.*.tmp'):      # left by a save that was killed
            stale.unlink(missing_ok=True)
        ckpt = self.run_dir / CHECKPOINT
        resumed = cfg.resume and ckpt.is_file()
        if resumed:
            self.agent = SDAC.load(ckpt, device=cfg.device)
            _, meta = checkpoint.load_file(ckpt)
            if 'trainer' not in meta:
                raise checkpoint.CheckpointError(f'{ckpt}: no trainer state in the checkpoint')
            self._restore_trainer_state(meta['trainer'])
            log.info('resumed from %s at %d steps', ckpt, self.steps)
            self._warn_ignored_settings(self.agent.cfg)
            # the checkpoint's settings drive the loop too (update rate, random start, ...)
            self.sdac_cfg = self.agent.cfg
        elif cfg.init_from:
            self._init_from(Path(cfg.init_from), obs_dim, act_dim, num_costs, streams)
        else:
            if cfg.init_policy and self.sdac_cfg.random_start_steps:
                # a trained actor acts from the first step: uniform random actions would only
                # topple the fleet and fill the fresh critics' replay with falls
                log.info('init_policy: random_start_steps %d -> 0',
                         self.sdac_cfg.random_start_steps)
                self.sdac_cfg = dataclasses.replace(self.sdac_cfg, random_start_steps=0)
            self.agent = SDAC(obs_dim, act_dim, num_costs, self.sdac_cfg, num_streams=streams,
                              device=cfg.device)
            if cfg.init_policy:
                self._init_policy(Path(cfg.init_policy))
        if cfg.rollback_unsafe and not resumed and (cfg.init_from or cfg.init_policy):
            self._save_policy(self.run_dir / LAST_SAFE_POLICY)   # the warm start's actor
        for start, cap in cfg.log_std_max_schedule.items():   # every cap is valid: fail now
            try:
                self.agent.set_log_std_max(cap)
            except ValueError as exc:
                raise ValueError(f'log_std_max_schedule at step {start}: {exc}') from None
        self._apply_log_std_schedule()                          # the cap of this step
        if cfg.explorers and cfg.explorer_states == 'drop':
            # the policy step on the policy's own robots' states (TrainConfig.explorer_states)
            self.agent.set_policy_streams(range(cfg.num_envs - cfg.explorers))
        # rows after the checkpoint's step were logged by a run that was then killed
        self.logger = CsvLog(self.run_dir / 'progress.csv', max_steps=self.steps)
        self.eval_log = CsvLog(self.run_dir / 'eval.csv', max_steps=self.steps)
        if cfg.tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter
                self._tb = SummaryWriter(str(self.run_dir / 'tb'))
            except Exception as exc:  # tensorboard not installed
                log.warning('TensorBoard disabled: %s', exc)

    # ------------------------------------------------------------------ state
    def _warn_ignored_settings(self, stored) -> None:
        mine, theirs = self.sdac_cfg.to_dict(), stored.to_dict()
        diff = {k: (theirs.get(k), v) for k, v in mine.items()
                if k != 'device' and theirs.get(k) != v}
        if diff:
            log.warning('resuming with the checkpoint\'s SDAC settings; ignored: %s '
                        '(start a new run_dir with init_from to change them)',
                        ', '.join(f'{k}={b!r} (checkpoint {a!r})' for k, (a, b) in diff.items()))

    def _init_from(self, src: Path, obs_dim: int, act_dim: int, num_costs: int,
                   streams: int) -> None:
        """Warm start from another run's checkpoint with this run's SDAC settings."""
        import shutil

        from sdac_ros.agent import SDAC

        if src.is_dir():
            src = src / CHECKPOINT
        if not src.is_file():
            raise FileNotFoundError(f'init_from: no checkpoint at {src}')
        self.agent = SDAC(obs_dim, act_dim, num_costs, self.sdac_cfg, num_streams=streams,
                          device=self.cfg.device)
        self.agent.restore(str(src))          # checks dims and architecture
        _, meta = checkpoint.load_file(src)
        if 'trainer' not in meta:
            raise checkpoint.CheckpointError(f'{src}: no trainer state in the checkpoint')
        self._restore_trainer_state(meta['trainer'])
        source = json.loads(meta['trainer'])
        # where each earlier segment of this run's history came from (policy cards show it)
        self.lineage = list(source.get('lineage', [])) + [{
            'from': str(src), 'steps': self.steps,
            'sdac': source.get('train_config', {}).get('sdac', {}),
            'preset': source.get('train_config', {}).get('preset')}]
        for name in ('progress.csv', 'eval.csv'):   # one continuous learning curve
            if (src.parent / name).is_file() and not (self.run_dir / name).is_file():
                shutil.copyfile(src.parent / name, self.run_dir / name)
        self.start_updates = self.updates          # critic_warmup_updates counts from here
        log.info('warm start from %s at %d steps with this run\'s settings', src, self.steps)

    def _init_policy(self, src: Path) -> None:
        """Warm start the actor and normaliser from a policy file (critics fresh)."""
        from sdac_ros.agent import Policy
        from sdac_ros.task import TaskConfig

        policy = Policy.from_file(src)                       # FileNotFoundError / ValueError
        robot = policy.info.get('robot')
        if robot is not None and robot != self.spec.name:
            if not self.spec.takes_policy_of(robot):
                raise ValueError(f'init_policy: {src} is a policy for {robot!r}, this run '
                                 f'trains {self.spec.name!r}')
            log.info('init_policy: %s is a policy for %r, which %r is a variant of',
                     src, robot, self.spec.name)
        self.agent.load_policy(policy.tensors())
        # the task settings the policy was trained with, as they are scored: the training-only
        # fields (TaskConfig.TRAINING_ONLY: command focus, pushes, assist, tilt surrogate)
        # change what a run trains on, not what the policy's inputs and actions mean
        try:
            theirs = TaskConfig(**policy.info.get('task', {})).__dict__
        except (TypeError, ValueError) as exc:      # a policy from another version
            log.warning('init_policy: cannot read the policy\'s task settings: %s', exc)
            theirs = {}
        mine = self.task_cfg.__dict__
        training_only = set(TaskConfig.TRAINING_ONLY) | {'command_focus_ranges'}
        diff = sorted(k for k in mine if k not in training_only and mine[k] != theirs.get(k))
        if diff:
            log.warning('init_policy: this run\'s task differs from the policy\'s in %s',
                        ', '.join(f'{k}={mine[k]!r} (policy {theirs.get(k)!r})' for k in diff))
        self.lineage = [{'from': str(src), 'steps': 0, 'policy': True,
                         'policy_steps': policy.info.get('steps'),
                         'sdac': {}, 'preset': policy.info.get('preset')}]
        log.info('actor and normaliser from %s (its %s steps); critics fresh, the first %d '
                 'updates train them only', src, policy.info.get('steps'),
                 self.cfg.critic_warmup_updates)

    def _trainer_state(self) -> str:
        return json.dumps({'steps': self.steps, 'updates': self.updates, 'rounds': self.rounds,
                           'steps_since_update': self.steps_since_update,
                           'elapsed': self.elapsed, 'history': self.history,
                           'actor_streams': {str(k): v for k, v in self._actor_streams.items()},
                           'lineage': self.lineage, 'start_updates': self.start_updates,
                           'assist_scale': self.assist_scale,
                           'command_scale': self.command_scale,
                           'train_config': self.cfg.to_dict()})

    def _restore_trainer_state(self, text: str) -> None:
        s = json.loads(text)
        self.steps, self.updates = int(s['steps']), int(s['updates'])
        self.rounds, self.steps_since_update = int(s['rounds']), int(s['steps_since_update'])
        self.elapsed, self.history = float(s['elapsed']), list(s['history'])
        self._actor_streams = {int(k): int(v) for k, v in s.get('actor_streams', {}).items()}
        self.lineage = list(s.get('lineage', []))
        self.start_updates = int(s.get('start_updates', 0))
        self.assist_scale = float(s.get('assist_scale', 1.0))
        self.command_scale = float(s.get('command_scale', self.command_scale))

    def _apply_log_std_schedule(self) -> None:
        """The actor's log σ cap for the current step count (TrainConfig.log_std_max_schedule;
        the agent's own sdac.log_std_max before the schedule's first step)."""
        if self.cfg.log_std_max_schedule:
            self.agent.set_log_std_max(log_std_cap(self.cfg.log_std_max_schedule, self.steps,
                                                   self.agent.cfg.log_std_max))

    def _seed_step_check(self) -> None:
        """One step-check seed per update, a pure function of (seed, update): ψ_old and ψ
        of this update see the same rollout, and a resumed run the same sequence."""
        if self._step_check is not None:
            self._step_check.seed = int(np.random.SeedSequence(
                [self.cfg.seed, self.updates, 7]).generate_state(1)[0])

    def _policy_step_due(self) -> bool:
        """False during the critic warm-up: this run_dir's first `critic_warmup_updates`
        updates (a warm start from another run's checkpoint counts from its update count)."""
        return self.updates - self.start_updates >= self.cfg.critic_warmup_updates

    def save_checkpoint(self, name: str = CHECKPOINT) -> Path:
        """Atomic: the previous checkpoint stays loadable until the new one is complete."""
        path = self.run_dir / name
        tensors, meta = self.agent.state(include_replay=True)
        meta['trainer'] = self._trainer_state()
        checkpoint.save_file(path, tensors, meta)
        return path

    def policy_bytes(self) -> bytes:
        from sdac_ros.agent import Policy
        return Policy.from_tensors(self.agent.export_policy(),
                                   info=self.policy_metadata()).to_bytes()

    def policy_metadata(self) -> dict[str, Any]:
        # robot_file: the YAML trained with, so a run on a robot outside config/robots can be
        # found again (sim_bridge.robot.load_policy_robot)
        return {'robot': self.spec.name, 'robot_file': str(self.spec.source),
                'preset': self.cfg.preset, 'steps': self.steps,
                'task': self.cfg.task, 'seed': self.cfg.seed}

    # ------------------------------------------------------------- collection
    @property
    def round_seed(self) -> int:
        # one seed per episode round, a pure function of (seed, round)
        return int(np.random.SeedSequence([self.cfg.seed, self.rounds]).generate_state(1)[0])

    def _act(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.steps < self.sdac_cfg.random_start_steps:
            # uniform exploration: μ(a|s) = 2^−A on [−1, 1]^A
            rng = np.random.default_rng([self.cfg.seed, self.steps])
            a = rng.uniform(-1.0, 1.0, size=(obs.shape[0], self.env.act_dim))
            return a, np.full(obs.shape[0], -self.env.act_dim * math.log(2.0))
        if self._explorer_offset is not None:   # the fleet's last robots: log σ + Δ (+ η·ĝ)
            return self.agent.act(obs, log_std_offset=self._explorer_offset,
                                  mean_push=self._explorer_push)
        return self.agent.act(obs)

    def iterate(self) -> Iterator[dict[str, Any]]:
        """Collect with the local fleet and update; yields the stats of every update."""
        if self.env is None:
            raise RuntimeError("iterate() needs collector='local'")
        env, n = self.env, self.cfg.num_envs
        ids = np.arange(n)
        ep_len = self.task_cfg.episode_length
        while self.steps < self.cfg.total_steps:
            t_round = time.perf_counter()
            self._apply_log_std_schedule()
            # training harness (TaskConfig.assist_gains): linear or gated schedule
            gated = self.task_cfg.assist_fall_target > 0.0
            env.assist_scale = (self.assist_scale if gated
                                else self.task_cfg.assist_scale(self.steps))
            # command curriculum (TaskConfig.command_curriculum_steps): linear or gated
            curriculum = self.task_cfg.command_curriculum_steps > 0
            cmd_gated = self.task_cfg.command_curriculum_fall_target > 0.0
            env.command_scale = (self.command_scale if cmd_gated
                                 else self.task_cfg.command_scale(self.steps))
            obs = env.reset(seed=self.round_seed)
            ep_reward = np.zeros(n)
            ep_costs = np.zeros((n, env.num_costs))
            ep_fallen = np.zeros(n, dtype=bool)
            pending: list[dict[str, Any]] = []
            for _ in range(ep_len):
                a, mu_logp = self._act(obs)
                res = env.step(a)
                self.agent.observe(ids, obs, a, mu_logp, res.reward, res.costs,
                                   res.terminated, res.truncated, res.final_obs)
                ep_reward += res.reward
                ep_costs += res.costs
                ep_fallen |= res.info['fallen']
                obs = res.obs
                self.steps += n
                self.steps_since_update += n
                if self._update_due(self.sdac_cfg.random_start_steps):
                    self.steps_since_update = 0
                    self._seed_step_check()
                    stats = self.agent.update(
                        policy_step=self._policy_step_due())
                    self.updates += 1
                    pending.append(stats)
            self.rounds += 1
            self.elapsed += time.perf_counter() - t_round
            row = {'steps': self.steps, 'updates': self.updates, 'rounds': self.rounds,
                   'time': round(self.elapsed, 1),
                   'reward_per_step': float(ep_reward.mean() / ep_len),
                   'fall_rate': float(ep_fallen[:n - self.cfg.explorers].mean())}
            if self.cfg.explorers:   # fall_rate: the policy's robots; here the explorers'
                row['fall_rate/explorers'] = float(ep_fallen[n - self.cfg.explorers:].mean())
            if env.assisted:
                row['assist_scale'] = env.assist_scale
                if gated:
                    self.assist_scale = self.task_cfg.next_assist_scale(
                        self.assist_scale, n * ep_len, row['fall_rate'])
            if curriculum:
                row['command_scale'] = env.command_scale
                if cmd_gated:
                    self.command_scale = self.task_cfg.next_command_scale(
                        self.command_scale, n * ep_len, row['fall_rate'])
            for name, rate in zip(env.cost_names, ep_costs.mean(axis=0) / ep_len):
                row[f'cost_{name}'] = float(rate)
            if pending:
                last = pending[-1]
                row.update({k: v for k, v in last.items() if isinstance(v, (int, float))})
                # every update of the round counted by policy-step kind (the step/<kind>
                # columns above are the last update's one-hot only): round/<kind> = how many
                # of the round's updates took that kind of step
                kinds = sorted({key for stats in pending for key in stats
                                if key.startswith('step/')})
                for key in kinds:
                    row['round/' + key.removeprefix('step/')] = int(
                        sum(stats.get(key, 0.0) for stats in pending))
                if any('step_check/vetoed' in stats for stats in pending):
                    # TrainConfig.step_check_robots: the round's steps the rollout turned down
                    row['round/vetoed'] = int(sum(stats.get('step_check/vetoed', 0.0)
                                                  for stats in pending))
            row['eval'] = None
            if self.cfg.eval_every and (self.steps // self.cfg.eval_every
                                        > (self.steps - n * ep_len) // self.cfg.eval_every):
                row['eval'] = self.run_evaluation()
            self.logger.write(row)
            if self._tb is not None:
                for k, v in row.items():
                    if isinstance(v, (int, float)):
                        self._tb.add_scalar(k, v, self.steps)
            if self.rounds % self.cfg.checkpoint_every == 0:
                self.save_checkpoint()
            if self._best_checkpoint_due:
                # after the row is logged: resuming from it continues right after this round
                self.save_checkpoint(BEST_CHECKPOINT)
                self._best_checkpoint_due = False
            row['cost_limits'] = list(env.cost_limits)
            row['cost_names'] = list(env.cost_names)
            row['time_left'] = self.time_left()
            yield row
        self.save_checkpoint()

    def time_left(self) -> float:
        if self.steps == 0:
            return float('nan')
        return self.elapsed / self.steps * max(self.cfg.total_steps - self.steps, 0)

    def best_rms_vx(self) -> float:
        """Score (v_x tracking error, m/s) of the saved best policy (inf if none)."""
        saved = [h.get('best_score', h['rms_vx']) for h in self.history if h.get('saved_best')]
        return min(saved, default=float('inf'))

    def _evaluate(self, seed: int, noisy: dict[str, torch.Tensor] | None = None,
                  draw: int = 0):
        """The evaluation on `seed` of the agent's deterministic actor, or, given policy
        tensors `noisy`, of that policy with its own noise: a ~ π(·|s) from a generator
        seeded by (`seed`, `draw`), so every policy judged with the same draw gets the same
        noise."""
        from sdac_ros.training import evaluate as ev   # module attribute: tests replace it
        if noisy is None:
            def act(o):
                return self.agent.act(o, deterministic=True)[0]
        else:
            from sdac_ros.agent import Policy
            policy = Policy.from_tensors(noisy)
            # (torch's CPU generator keeps 32 bits of a seed: mix both into 32)
            mixed = np.random.SeedSequence([int(seed), int(draw)]).generate_state(1)[0]
            gen = torch.Generator().manual_seed(int(mixed))

            def act(o):
                return policy.act(o, deterministic=False, generator=gen)
        return ev.evaluate(act, robot=self.cfg.robot, episodes=self.cfg.eval_episodes,
                           seed=seed, task_overrides=self.cfg.task,
                           num_threads=self.cfg.num_threads)

    def _noise_falls(self, seeds: list[int], tensors: dict[str, torch.Tensor] | None = None
                     ) -> int:
        """TrainConfig.rollback_noise_falls: episodes that fell over `seeds` with the
        policy `tensors` (default: the agent's) run with its own noise, this evaluation's
        draw (the step count: fresh noise for each judgement, the same for every policy in
        it)."""
        tensors = self.agent.export_policy() if tensors is None else tensors
        return sum(round(r.fall_rate * r.episodes)
                   for r in (self._evaluate(s, noisy=tensors, draw=self.steps) for s in seeds))

    def run_evaluation(self) -> dict[str, Any]:
        t0 = time.perf_counter()
        res = self._evaluate(EVAL_SEED)
        d = res.to_dict()
        d.pop('per_episode', None)                 # keeps the checkpoint's history small
        d.update(steps=self.steps, time=round(self.elapsed, 1))
        self.history.append(d)
        checks, score = None, None
        candidate = res.safe and res.rms_vx < self.best_rms_vx()
        if candidate or self.cfg.rollback_unsafe:
            # A candidate for best_policy (what `sdac-ship --best` ships). Picking the
            # minimum of many noisy evaluations on one seed selects for luck, so it must
            # also keep every limit without a fall on every held-out seed of
            # `confirm_seeds`, and it is scored by the mean RMS over all of its seeds.
            # rollback_unsafe judges every evaluation on those seeds too.
            checks = [self._evaluate(s) for s in self.cfg.confirm_seeds]
            score = float(np.mean([res.rms_vx] + [c.rms_vx for c in checks]))
            d.update(confirm_rms_vx=float(np.mean([c.rms_vx for c in checks])),
                     confirm_limits_met=all(c.limits_met for c in checks),
                     confirm_fall_rate=max(c.fall_rate for c in checks))
        if candidate and all(c.safe for c in checks) and score < self.best_rms_vx():
            d.update(self._save_best(score))
        if res.safe:
            d['kept_candidate'] = self._keep_candidate(res.rms_vx)
        if self.cfg.rollback_unsafe:
            d.update(self._rollback(res.safe and all(c.safe for c in checks), score))
            if d.get('backtrack_beta'):          # a kept backtrack is the actor in use now
                if d['backtrack_score'] < self.best_rms_vx():
                    d.update(self._save_best(d['backtrack_score']))
                d['backtrack_candidate'] = self._keep_candidate(
                    d['backtrack_rms_vx'], tag=f'_b{round(1000 * d["backtrack_beta"])}')
        d['eval_seconds'] = time.perf_counter() - t0
        flat = {k: v for k, v in d.items() if not isinstance(v, list)}
        for name, rate in zip(res.cost_names, res.cost_rates):
            flat[f'cost_{name}'] = rate
        self.eval_log.write(flat)
        return d

    def _save_best(self, score: float) -> dict[str, Any]:
        """The agent's actor as best_policy.safetensors (its best checkpoint follows after
        the round's row, with keep_best_checkpoint); returns the evaluation's log fields."""
        self._save_policy(self.run_dir / 'best_policy.safetensors')
        self._best_checkpoint_due = self.cfg.keep_best_checkpoint
        return {'saved_best': True, 'best_score': score}

    def _rollback(self, safe: bool, score: float) -> dict[str, Any]:
        """TrainConfig.rollback_unsafe after an evaluation with verdict `safe` (every seed)
        and `score` (mean RMS v_x over the seeds): a kept actor becomes the last safe one;
        any other is replaced by it (actor and normaliser; critics, optimisers and replay
        stay). Kept = safe and, with `rollback_margin` m, score ≤ the lowest score of the
        run's kept actors on the same seeds + m. Returns the evaluation's log fields."""
        from sdac_ros.agent import Policy

        path = self.run_dir / LAST_SAFE_POLICY
        margin = self.cfg.rollback_margin
        # scores compare only over the same seeds (a resumed or branched run may name others)
        seeds = [EVAL_SEED, *self.cfg.confirm_seeds]
        # the kept actor's score: a kept backtrack's own, else the evaluated actor's
        ref = min((h.get('backtrack_score', h['rollback_score']) for h in self.history
                   if h.get('rollback_kept') and h.get('rollback_seeds', seeds) == seeds),
                  default=math.inf)
        fields: dict[str, Any] = {'rollback_score': score, 'rollback_seeds': seeds}
        within = safe and (margin is None or score <= ref + margin)
        noisy = self.cfg.rollback_noise_falls is not None
        noise_bound = math.inf                      # most noisy falls a kept actor may have
        if noisy and path.is_file() and (within or self.cfg.rollback_backtrack):
            # the last safe actor's noisy falls, on this evaluation's draws
            fields['noise_ref_falls'] = self._noise_falls(seeds, Policy.from_file(path).tensors())
            noise_bound = fields['noise_ref_falls'] + self.cfg.rollback_noise_falls
        if within and noisy:
            fields['noise_falls'] = self._noise_falls(seeds)
            within = fields['noise_falls'] <= noise_bound
        if within:
            self._save_policy(path)
            return {**fields, 'rollback_kept': True, 'rolled_back': False,
                    'rollback_steps': self.steps}
        if not path.is_file():                      # no safe actor yet: nothing to go back to
            return {**fields, 'rollback_kept': False, 'rolled_back': False}
        last = Policy.from_file(path)
        if self.cfg.rollback_backtrack:
            kept = self._backtrack(last.tensors(), seeds,
                                   math.inf if margin is None else ref + margin,
                                   noise_bound if noisy else None)
            if kept is not None:
                beta, kept_score, eval_rms, kept_falls = kept
                self._save_policy(path)
                log.info('rollback_backtrack: kept %g of the way from the actor of %d steps '
                         '(score %.3f)', beta, int(last.info.get('steps', -1)), kept_score)
                out = {**fields, 'rollback_kept': True, 'rolled_back': False,
                       'rollback_steps': self.steps, 'backtrack_beta': beta,
                       'backtrack_score': kept_score, 'backtrack_rms_vx': eval_rms}
                if kept_falls is not None:
                    out['backtrack_noise_falls'] = kept_falls
                return out
            fields['backtrack_beta'] = 0.0
        self.agent.load_policy(last.tensors())
        steps = int(last.info.get('steps', -1))
        why = ('fell or broke a limit' if not safe else
               'was slower than the margin allows' if margin is not None and score > ref + margin
               else 'fell more often under its own noise than the last safe actor')
        log.info('rollback_unsafe: the evaluation at %d steps %s; back to the actor of %d '
                 'steps', self.steps, why, steps)
        return {**fields, 'rollback_kept': False, 'rolled_back': True, 'rollback_steps': steps}

    def _backtrack(self, safe: dict[str, Any], seeds: list[int], bound: float,
                   noise_bound: float | None = None
                   ) -> tuple[float, float, float, int | None] | None:
        """TrainConfig.rollback_backtrack: θ_β = θ_s + β (θ − θ_s) for β = 1/2, 1/4, …
        between the last safe policy `safe` (θ_s) and the agent's (θ); the agent takes each
        in turn. Returns (β, score, RMS v_x on the evaluation seed, noisy falls or None) of
        the first one safe on every seed of `seeds` with score (mean RMS v_x over them) ≤
        `bound` and, given `noise_bound`, at most that many falls over the seeds under its
        own noise (TrainConfig.rollback_noise_falls); None if none is (the agent then holds
        the last try: the caller puts θ_s back)."""
        new = self.agent.export_policy()
        for i in range(1, self.cfg.rollback_backtrack + 1):
            beta = 0.5 ** i
            self.agent.load_policy({k: (safe[k] + beta * (v - safe[k])
                                        if k.startswith(('actor.', 'obs_norm.mean',
                                                         'obs_norm.std')) else v)
                                    for k, v in new.items()})
            results = []
            for seed in seeds:                   # stop at the first seed it fails
                results.append(self._evaluate(seed))
                if not results[-1].safe:
                    break
            else:
                score = float(np.mean([r.rms_vx for r in results]))
                if score > bound:
                    continue
                falls = None if noise_bound is None else self._noise_falls(seeds)
                if falls is None or falls <= noise_bound:
                    return beta, score, float(results[0].rms_vx), falls
        return None

    def _save_policy(self, path: Path, **info: Any) -> None:
        """Export the current actor + normaliser as a policy file (atomic write)."""
        from sdac_ros.agent import Policy
        Policy.from_tensors(self.agent.export_policy(),
                            info={**self.policy_metadata(), **info}).save(path)

    def _keep_candidate(self, rms_vx: float, tag: str = '') -> bool:
        """Save this policy into candidates/ if it is among the `keep_candidates` lowest
        RMS v_x of the safe evaluations there; drop the worst beyond that. True if kept.
        `tag` marks the file name of a kept backtrack (policy_<steps>_b<1000 β>)."""
        k = self.cfg.keep_candidates
        if k <= 0:
            return False
        from sdac_ros.agent import Policy
        folder = self.run_dir / 'candidates'
        kept = []                                          # (rms_vx, path) of the kept ones
        for f in folder.glob('policy_*.safetensors') if folder.is_dir() else []:
            try:
                kept.append((float(Policy.from_file(f).info['eval_rms_vx']), f))
            except (KeyError, ValueError, OSError):
                continue                                   # not ours: leave it alone
        kept.sort()
        if len(kept) >= k and rms_vx >= kept[k - 1][0]:
            return False
        folder.mkdir(exist_ok=True)
        self._save_policy(folder / f'policy_{self.steps:09d}{tag}.safetensors',
                          eval_rms_vx=rms_vx)
        for _, f in kept[k - 1:]:                          # the new one pushed these out
            f.unlink()
        return True

    # ------------------------------------------------------ topic collector
    def ingest(self, actor_id: int, arrays: dict[str, np.ndarray]) -> None:
        """Transitions of one actor (a contiguous chunk of its trajectory)."""
        stream = self._actor_streams.get(actor_id)
        if stream is None:
            if len(self._actor_streams) >= self.agent.num_streams:
                raise ValueError(f'too many actors: {self.agent.num_streams} streams in use')
            stream = self._actor_streams[actor_id] = len(self._actor_streams)
        self.agent.add_segment(stream, arrays)
        n = int(np.asarray(arrays['reward']).shape[0])
        self._topic_sums[0] += float(np.sum(arrays['reward']))
        self._topic_sums[1:] += np.asarray(arrays['costs'], dtype=np.float64).reshape(n, -1).sum(0)
        self._topic_count += n
        self.steps += n
        self.steps_since_update += n

    def _update_due(self, min_steps: int) -> bool:
        """An update is due every `update_every` steps once `min_steps` are collected and one
        replay stream holds a full segment (with random_start_steps = 0 the first
        `update_every` steps of a large fleet are shorter than a segment per robot)."""
        return (self.steps_since_update >= self.sdac_cfg.update_every
                and self.steps >= min_steps
                and self.agent.replay.can_sample(self.sdac_cfg.segment_length))

    def maybe_update(self) -> dict[str, Any] | None:
        if not self._update_due(min(self.sdac_cfg.random_start_steps, self.sdac_cfg.batch_size)):
            return None
        t0 = time.perf_counter()
        self.steps_since_update = 0
        self._apply_log_std_schedule()
        self._seed_step_check()
        stats = self.agent.update(policy_step=self._policy_step_due())
        self.updates += 1
        self.elapsed += time.perf_counter() - t0
        stats = {**stats, 'steps': self.steps, 'updates': self.updates,
                 'time': round(self.elapsed, 1)}
        if self._topic_count:
            # per-step rates over the transitions received since the previous update
            rates = self._topic_sums / self._topic_count
            stats['reward_per_step'] = float(rates[0])
            for name, rate in zip(self.cost_names, rates[1:]):
                stats[f'cost_{name}'] = float(rate)
            self._topic_sums[:] = 0.0
            self._topic_count = 0
        self.logger.write(stats)
        return stats

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
        if self._tb is not None:
            self._tb.close()
        if self._unlock is not None:
            self._unlock()                         # a finalizer runs at most once
