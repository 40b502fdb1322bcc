"""train_node: the pure logic (parameters → TrainConfig, diagnostics, progress) by hand, and
process-level tests: topic mode learning from a policy_node actor (which applies the new
weights) while wrong-layout messages are counted and dropped; SIGKILL during checkpoint saves
leaves the previous checkpoint loadable; a killed train_node resumes.

Process-level tests talk on a random ROS_DOMAIN_ID of this module (101..200) with discovery
limited to localhost; children are stopped in `finally`, every wait is bounded.
"""
from __future__ import annotations

import math
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOMAIN_ID = random.Random(os.getpid() ^ time.time_ns() ^ 0x5A5A).randint(101, 200)

#: a tiny SDAC (fast updates on 2 cores); the actor keeps the 'fast' preset sizes so the
#: weights fit policy_node's random-init actor
TINY_SDAC = ('{batch_size: 100, latest_steps: 20, segment_length: 20, update_every: 100, '
             'random_start_steps: 0, critic_hidden: [32, 32], critic_epochs: 1, n_atoms: 5, '
             'n_target_atoms: 10, replay_size: 4000}')


def _env() -> dict[str, str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1',
               OMP_NUM_THREADS='1', RCUTILS_LOGGING_BUFFERED_STREAM='0')
    env['PYTHONPATH'] = os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p])
    return env


# ------------------------------------------------------------------------ pure functions
def test_parameters_cover_train_config_and_yaml_files():
    """Every TrainConfig field is a parameter with TrainConfig's default; the YAML files hold
    exactly the declared parameters, with the declared types."""
    import dataclasses

    from sdac_ros.nodes import record_node, train_node
    from sdac_ros.training import TrainConfig

    defaults = train_node.parameter_defaults()
    base = TrainConfig()
    for f in dataclasses.fields(TrainConfig):
        assert f.name in defaults, f'TrainConfig.{f.name} has no train_node parameter'
        if f.name in ('sdac', 'task', 'log_std_max_schedule'):
            assert yaml.safe_load(defaults[f.name]) == getattr(base, f.name)
        elif f.name not in ('run_dir', 'init_from', 'init_policy', 'rollback_margin',
                            'rollback_noise_falls'):
            assert defaults[f.name] == getattr(base, f.name), f.name
    assert defaults['rollback_margin'] < 0 and base.rollback_margin is None   # < 0 = None
    assert train_node.train_config_from_params({'rollback_margin': -1.0}).rollback_margin \
        is None
    assert train_node.train_config_from_params(
        {'rollback_margin': 0.02, 'rollback_unsafe': True, 'eval_every': 8000}
    ).rollback_margin == 0.02
    assert defaults['rollback_noise_falls'] < 0 and base.rollback_noise_falls is None
    assert train_node.train_config_from_params(
        {'rollback_noise_falls': -1}).rollback_noise_falls is None
    assert train_node.train_config_from_params(
        {'rollback_noise_falls': 2, 'rollback_unsafe': True, 'eval_every': 8000}
    ).rollback_noise_falls == 2
    assert defaults['init_from'] == '' and base.init_from is None      # '' = None
    assert defaults['init_policy'] == '' and base.init_policy is None
    for name, declared in (('train_node', defaults),
                           ('record_node', {k: v[0] for k, v in
                                            record_node.PARAMETERS.items()})):
        doc = yaml.safe_load((ROOT / 'config' / f'{name}.yaml').read_text())
        params = doc['/**']['ros__parameters']
        assert set(params) == set(declared), (name, set(params) ^ set(declared))
        for key, value in params.items():
            assert type(value) is type(declared[key]), (name, key, value, declared[key])


def test_train_config_from_params():
    from sdac_ros.nodes.train_node import parse_mapping, train_config_from_params

    cfg = train_config_from_params({'robot': 'laikago', 'collector': 'topic', 'run_dir': '',
                                    'sdac': '{batch_size: 200, critic_hidden: [8, 8]}',
                                    'task': 'gait_frequency=8.0,episode_length=50',
                                    'total_steps': 1234, 'resume': False, 'unrelated': 1})
    assert cfg.robot == 'laikago' and cfg.collector == 'topic'
    assert cfg.run_dir == str(Path('runs') / 'laikago')          # '' = runs/<robot>
    assert cfg.sdac == {'batch_size': 200, 'critic_hidden': [8, 8]}
    assert cfg.task == {'gait_frequency': 8.0, 'episode_length': 50}
    assert cfg.total_steps == 1234 and cfg.resume is False
    assert train_config_from_params({'robot': '/a/b/my_bot.yaml'}).run_dir == \
        str(Path('runs') / 'my_bot')
    assert train_config_from_params({'run_dir': '/tmp/x'}).run_dir == '/tmp/x'
    assert train_config_from_params({'init_from': ''}).init_from is None
    assert train_config_from_params({'init_from': 'runs/a'}).init_from == 'runs/a'
    # the σ-cap schedule: a mapping string whose keys are env steps
    for text in ('{400000: -4.0, 480000: -4.5}', '400000=-4.0,480000=-4.5',
                 '{"480000": -4.5, "400000": -4}'):
        assert train_config_from_params({'log_std_max_schedule': text}) \
            .log_std_max_schedule == {400000: -4.0, 480000: -4.5}
    with pytest.raises(ValueError, match='log_std_max_schedule'):
        train_config_from_params({'log_std_max_schedule': '{ten: -4.0}'})
    assert parse_mapping('sdac', '') == {} and parse_mapping('sdac', '{}') == {}
    with pytest.raises(ValueError, match='parameter sdac must be a mapping'):
        parse_mapping('sdac', '[1, 2]')
    with pytest.raises(ValueError, match='key=value'):
        parse_mapping('task', 'a=1,b')
    with pytest.raises(ValueError, match='collector'):
        train_config_from_params({'collector': 'carrier_pigeon'})


def test_transition_window_rates_by_hand():
    from sdac_ros.nodes.train_node import TransitionWindow

    w = TransitionWindow(size=4, num_costs=2)
    r, c = w.rates()
    assert math.isnan(r) and np.isnan(c).all()
    w.add({'reward': np.array([1.0, 3.0]), 'costs': np.array([[1, 0], [0, 0]]),
           'truncated': np.array([False, True])})
    r, c = w.rates()
    assert r == 2.0 and list(c) == [0.5, 0.0]
    w.add({'reward': np.array([5.0, 7.0]), 'costs': np.array([[1, 1], [1, 1]]),
           'truncated': np.array([False, False])})
    assert w.rates()[0] == 4.0                      # 4 steps in the window
    w.add({'reward': np.array([9.0, 11.0]), 'costs': np.zeros((2, 2)),
           'truncated': np.array([True, False])})
    r, c = w.rates()                                # the oldest chunk fell out
    assert r == 8.0 and list(c) == [0.5, 0.5]
    assert w.total_steps == 6 and w.episodes == 2


def test_progress_row_and_line():
    from sdac_ros.nodes.train_node import format_duration, topic_progress_row
    from sdac_ros.training import format_progress

    row = topic_progress_row(steps=1000, updates=4, total_steps=5000, elapsed=50.0,
                             reward_per_step=-0.25, cost_rates=[0.01, 0.05, 0.3],
                             cost_names=['tilt', 'com_height', 'contact_timing'],
                             cost_limits=[0.025, 0.025, 0.4])
    assert row['time_left'] == 200.0                # 50 s per 1000 steps, 4000 to go
    assert row['cost_com_height'] == 0.05 and math.isnan(row['fall_rate'])
    line = format_progress(row)
    assert '1,000' in line and 'upd     4' in line and '-0.250' in line
    assert 'com_height=0.050/0.025!' in line and 'tilt=0.010/0.025 ' in line
    assert math.isnan(topic_progress_row(0, 0, 10, 0.0, math.nan, [math.nan], ['a'],
                                         [1.0])['time_left'])
    assert format_duration(3725) == '1h02m' and format_duration(185) == '3m05s'
    assert format_duration(12.4) == '12s' and format_duration(float('nan')) == '?'


def test_diagnostics_statuses():
    from sdac_ros.nodes.train_node import diagnostics_statuses, topic_progress_row

    names, limits = ['tilt', 'com_height', 'contact_timing'], [0.025, 0.025, 0.4]
    row = topic_progress_row(100, 2, 1000, 10.0, -0.5, [0.0, 0.1, 0.2], names, limits)
    counters = {'collector': 'topic', 'total_steps': 1000, 'dropped_messages': 3,
                'dropped_recent': True, 'ingested_messages': 7, 'actors': 2,
                'weights_version': 2}
    (n1, lvl1, msg1, v1), (n2, lvl2, msg2, v2) = diagnostics_statuses(
        row, counters, {'critic_loss': 0.5, 'step_kind': 'grad', 'flag': True}, '/learner')
    assert n1 == '/learner: cost rates' and lvl1 == 'warn' and 'com_height' in msg1
    assert 'tilt' not in msg1                       # only the violated limit is named
    assert v1['com_height_rate'] == 0.1 and v1['com_height_limit'] == 0.025
    assert n2 == '/learner: training' and lvl2 == 'warn' and '3' in msg2
    assert v2['dropped_messages'] == 3 and v2['actors'] == 2 and v2['weights_version'] == 2
    assert v2['update/critic_loss'] == 0.5 and 'update/step_kind' not in v2
    assert 'update/flag' not in v2
    row['eval'] = {'mean_return': -12.5, 'limits_met': False, 'cost_rates': [0.0, 0.0, 0.5]}
    _, (_, _, _, v2) = diagnostics_statuses(row, counters)
    assert v2['eval/mean_return'] == -12.5 and v2['eval/limits_met'] is False
    ok_row = topic_progress_row(100, 2, 1000, 10.0, -0.5, [0.0, 0.0, 0.4], names, limits)
    (_, lvl1, _, _), (_, lvl2, _, _) = diagnostics_statuses(
        ok_row, {**counters, 'dropped_recent': False})
    assert lvl1 == 'ok' and lvl2 == 'ok'            # at the limit is within it
    empty = topic_progress_row(0, 0, 1000, 0.0, math.nan, [math.nan] * 3, names, limits)
    (_, lvl1, msg1, _), _ = diagnostics_statuses(empty, {})
    assert lvl1 == 'ok' and 'no cost data' in msg1


# --------------------------------------------------------------------------- processes
def _stop(proc: subprocess.Popen, sig=signal.SIGINT, timeout: float = 20.0) -> int:
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
    return proc.returncode


class Children:
    """Child processes with their logs; `spawn(name, module, params_file=None, **params)`."""

    def __init__(self) -> None:
        self.env = _env()
        self.procs: dict[str, tuple[subprocess.Popen, object]] = {}

    def spawn(self, name: str, module: str, params_file: Path | None = None,
              **params) -> subprocess.Popen:
        args = [sys.executable, '-m', module, '--ros-args', '-r', f'__node:={name}']
        if params_file is not None:
            args += ['--params-file', str(params_file)]
        for key, value in params.items():
            if isinstance(value, bool):
                value = 'true' if value else 'false'
            args += ['-p', f'{key}:={value}']
        log = tempfile.TemporaryFile(mode='w+')
        proc = subprocess.Popen(args, env=self.env, cwd=str(ROOT), stdout=log,
                                stderr=subprocess.STDOUT)
        self.procs[name] = (proc, log)
        return proc

    def log(self, name: str) -> str:
        log = self.procs[name][1]
        log.flush()
        log.seek(0)
        return log.read()

    def check_alive(self, what: str, allow=()) -> None:
        for name, (proc, _) in self.procs.items():
            if name not in allow and proc.poll() is not None:
                raise AssertionError(f'{name} exited with {proc.returncode} while waiting for '
                                     f'{what}:\n{self.log(name)[-4000:]}')

    def dump(self) -> str:
        return '\n'.join(f'--- {n}:\n{self.log(n)[-2500:]}' for n in self.procs)

    def close(self) -> None:
        for proc, log in self.procs.values():
            _stop(proc)
            log.close()


def _wait(predicate, timeout: float, what: str, kids: Children, allow=(), tick=None) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if tick is not None:
            tick()
        if predicate():
            return
        kids.check_alive(what, allow)
        if tick is None:
            time.sleep(0.2)
    raise AssertionError(f'timed out after {timeout} s waiting for {what}:\n{kids.dump()}')


def _params_file(path: Path, **params) -> Path:
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}))
    return path


class Probe:
    """An in-process node on the module's domain: /diagnostics recorder + publishers."""

    def __init__(self) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=DOMAIN_ID)
        self.node = rclpy.create_node('train_test_probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.diag: list = []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, 50)

    def spin(self, seconds: float = 0.05) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def latest(self, suffix: str) -> dict[str, str] | None:
        """Values of the latest status whose name ends with suffix."""
        for msg in reversed(self.diag):
            for status in msg.status:
                if status.name.endswith(suffix):
                    return {kv.key: kv.value for kv in status.values}
        return None

    def value(self, suffix: str, key: str, default: float = -1.0) -> float:
        values = self.latest(suffix)
        return float(values[key]) if values and key in values else default

    def close(self) -> None:
        import rclpy
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown(context=self.context)


def _bad_transition_messages(obs_dim: int, act_dim: int):
    """Four messages /sdac/transitions must survive: wrong label, wrong size, wrong number of
    dims, a valid layout of other dimensions."""
    from std_msgs.msg import Float32MultiArray, MultiArrayDimension

    from sdac_ros.nodes.messages import pack_transitions

    L = 4
    rng = np.random.default_rng(1)
    good = {'obs': rng.normal(size=(L, obs_dim)), 'action': rng.uniform(-1, 1, (L, act_dim)),
            'mu_logp': np.zeros(L), 'reward': np.zeros(L), 'costs': np.zeros((L, 3)),
            'terminated': np.zeros(L, bool), 'truncated': np.zeros(L, bool),
            'next_obs': rng.normal(size=(L, obs_dim))}
    wrong_label = pack_transitions(9, good)
    wrong_label.layout.dim[1].label = 'obs:1|action:1'
    wrong_size = pack_transitions(9, good)
    wrong_size.data = wrong_size.data[:-3]
    few_dims = Float32MultiArray()
    few_dims.layout.dim = [MultiArrayDimension(label='steps', size=2, stride=2)]
    few_dims.data = [0.0, 1.0]
    other = pack_transitions(9, {**good, 'obs': good['obs'][:, :5],
                                 'next_obs': good['next_obs'][:, :5]})
    return [wrong_label, wrong_size, few_dims, other]


def test_topic_mode_learns_from_a_policy_node_actor(tmp_path):
    """sim_bridge_node ⇄ policy_node (collect) → train_node (topic): updates happen, the actor
    applies the new weights, wrong-layout messages are counted and dropped (no crash), the
    checkpoint is loadable and SIGINT stops the learner cleanly."""
    from sdac_ros.nodes.messages import TRANSITIONS_QOS
    from sdac_ros.task import observation_dim
    from sim_bridge.robot import load_robot
    from std_msgs.msg import Float32MultiArray

    spec = load_robot('mini_cheetah')
    run_dir = tmp_path / 'run'
    params = _params_file(
        tmp_path / 'train.yaml', collector='topic', run_dir=str(run_dir), num_threads=1,
        total_steps=1_000_000, sdac=TINY_SDAC, checkpoint_every=1, num_streams=4,
        progress_period=2.0, diagnostics_period=0.5)
    kids, probe = Children(), None
    try:
        probe = Probe()
        pub = probe.node.create_publisher(Float32MultiArray, '/sdac/transitions',
                                          TRANSITIONS_QOS)
        kids.spawn('train_node', 'sdac_ros.nodes.train_node', params)
        kids.spawn('sim_bridge_node', 'sim_bridge.node', mode='lockstep',
                   command_source='random', seed=2)
        kids.spawn('policy_node', 'sdac_ros.nodes.policy_node', random_init=True,
                   use_sim_time=True, collect=True, actor_id=3, chunk_length=25,
                   episode_length=100, diagnostics_period=0.5)
        tick = lambda: probe.spin(0.1)  # noqa: E731
        _wait(lambda: probe.value(': training', 'updates') >= 1, 240.0,
              'the first update of train_node', kids, tick=tick)
        # the actor runs the learner's weights of an update ≥ 1
        _wait(lambda: probe.value('policy_node: policy', 'weights_version') >= 1, 60.0,
              'policy_node to apply updated weights', kids, tick=tick)
        assert 'applied policy weights version' in kids.log('policy_node')
        updates_before = probe.value(': training', 'updates')
        # wrong layouts: counted and dropped, the learner keeps learning
        bad = _bad_transition_messages(observation_dim(spec.n_joints, spec.n_legs),
                                       spec.n_joints)
        _wait(lambda: pub.get_subscription_count() >= 1, 30.0, 'train_node to subscribe',
              kids, tick=tick)
        for msg in bad:
            pub.publish(msg)
        _wait(lambda: probe.value(': training', 'dropped_messages') >= len(bad), 60.0,
              'the dropped messages in /diagnostics', kids, tick=tick)
        status = [s for m in probe.diag for s in m.status if s.name.endswith(': training')]
        assert any(s.level == b'\x01' for s in status)               # WARN while dropping
        assert 'dropped a transitions message' in kids.log('train_node')
        _wait(lambda: probe.value(': training', 'updates') > updates_before, 120.0,
              'updates after the dropped messages', kids, tick=tick)
        values = probe.latest(': training')
        assert int(values['actors']) == 1 and int(values['ingested_messages']) >= 4
        assert int(values['dropped_messages']) == len(bad)
        costs = probe.latest(': cost rates')
        for name in ('tilt', 'com_height', 'contact_timing'):
            assert 0.0 <= float(costs[f'{name}_rate']) <= 1.0
        assert float(costs['contact_timing_limit']) == 0.4
        _wait(lambda: re.search(r'steps\s+[\d,]+\s+upd\s+\d+', kids.log('train_node')),
              30.0, 'a progress line of train_node', kids, tick=tick)
        code = _stop(kids.procs['train_node'][0], signal.SIGINT, timeout=60.0)
        assert code == 0, kids.log('train_node')[-3000:]
        assert 'stopped: checkpoint' in kids.log('train_node')
        from sdac_ros.agent import SDAC
        agent = SDAC.load(run_dir / 'checkpoint.safetensors', device='cpu')
        assert agent.obs_dim == observation_dim(spec.n_joints, spec.n_legs)
        assert (run_dir / 'progress.csv').is_file()
    finally:
        if probe is not None:
            probe.close()
        kids.close()


SAVE_LOOP = textwrap.dedent("""
    import os, sys, time
    import numpy as np
    import sdac_ros.agent.checkpoint as ck
    from sdac_ros.training import TrainConfig, Trainer

    # test hook: the checkpoint bytes reach the disk slowly (40 pieces, ~1 s), so that a
    # kill lands inside the write of the temporary file most of the time
    _fdopen = os.fdopen

    class SlowFile:
        def __init__(self, fh):
            self.fh = fh
        def write(self, data):
            view = memoryview(data)
            step = max(1, len(view) // 40)
            for i in range(0, len(view), step):
                self.fh.write(view[i:i + step])
                self.fh.flush()
                time.sleep(0.02)
            return len(view)
        def __getattr__(self, name):
            return getattr(self.fh, name)
        def __enter__(self):
            return self
        def __exit__(self, *exc):
            return self.fh.__exit__(*exc)

    ck.os.fdopen = lambda fd, *a, **k: SlowFile(_fdopen(fd, *a, **k))
    cfg = TrainConfig(collector='topic', run_dir=sys.argv[1], resume=True, num_threads=1,
                      sdac=%s)
    t = Trainer(cfg, num_streams=2)
    D, A = t.agent.obs_dim, t.agent.act_dim
    rng = np.random.default_rng(t.steps)
    L = 50
    print('start', t.steps, flush=True)
    while True:
        t.ingest(0, dict(obs=rng.normal(size=(L, D)), action=rng.uniform(-1, 1, (L, A)),
                         mu_logp=np.zeros(L), reward=rng.normal(size=L),
                         costs=rng.uniform(0, 1, (L, 3)), terminated=np.zeros(L, bool),
                         truncated=np.zeros(L, bool), next_obs=rng.normal(size=(L, D))))
        print('saving', t.steps, flush=True)
        t.save_checkpoint()
        print('saved', t.steps, flush=True)
""")
SAVE_LOOP_SDAC = dict(batch_size=100, latest_steps=20, segment_length=20, update_every=100,
                      random_start_steps=0, critic_hidden=[32, 32], critic_epochs=1, n_atoms=5,
                      n_target_atoms=10, replay_size=20000)


def test_sigkill_during_checkpoint_saves_keeps_the_previous_one(tmp_path):
    """SIGKILL a learner that saves checkpoints back to back (`Trainer.save_checkpoint`, the
    call train_node makes), at random times, until kills have landed inside a save; every
    time the checkpoint on disk loads and holds the last save that completed (a kill during
    the write leaves a partial temporary file beside it, never a partial checkpoint)."""
    from sdac_ros.training import TrainConfig, Trainer

    script = tmp_path / 'save_loop.py'
    script.write_text(SAVE_LOOP % repr(SAVE_LOOP_SDAC))
    run_dir = tmp_path / 'run'
    rng = random.Random(7)
    mid_save = kills = partial_files = 0
    while kills < 6 and (partial_files < 1 or kills < 3):
        log = tempfile.TemporaryFile(mode='w+')
        proc = subprocess.Popen([sys.executable, str(script), str(run_dir)], env=_env(),
                                cwd=str(ROOT), stdout=log, stderr=subprocess.STDOUT)
        try:
            end = time.monotonic() + 180.0
            text = ''
            while text.count('saved') < 1:
                assert proc.poll() is None, text
                assert time.monotonic() < end, f'no checkpoint saved:\\n{text}'
                time.sleep(0.05)
                log.seek(0)
                text = log.read()
            time.sleep(rng.uniform(0.0, 0.5))
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=10)
            kills += 1
            log.seek(0)
            lines = log.read().split()
        finally:
            if proc.poll() is None:
                proc.kill()
            log.close()
        saved = [int(v) for k, v in zip(lines, lines[1:]) if k == 'saved']
        mid_save += lines[-2] == 'saving'          # killed between 'saving' and 'saved'
        leftovers = [p for p in run_dir.iterdir()
                     if 'checkpoint' in p.name and p.name != 'checkpoint.safetensors']
        partial_files += bool(leftovers)
        for tmp in leftovers:                      # what an interrupted write leaves
            tmp.unlink()
        resumed = Trainer(TrainConfig(collector='topic', run_dir=str(run_dir), resume=True,
                                      num_threads=1, sdac=SAVE_LOOP_SDAC), num_streams=2)
        # the last completed save; or the one in flight if its rename beat the kill
        assert resumed.steps in (saved[-1], saved[-1] + 50), (resumed.steps, saved[-3:])
        resumed.close()
    print(f'{mid_save} of {kills} kills landed inside a checkpoint save '
          f'({partial_files} left a partial temporary file)')
    assert mid_save >= 1 and partial_files >= 1, \
        f'no kill landed inside the write of a checkpoint in {kills} kills'


def test_train_node_local_mode_resumes_after_sigkill(tmp_path):
    """collector local: SIGKILL after a checkpointed episode round; a restart with resume
    continues from the checkpoint (steps > 0) and a SIGINT then stops it cleanly."""
    run_dir = tmp_path / 'run'
    params = _params_file(
        tmp_path / 'train.yaml', collector='local', run_dir=str(run_dir), num_envs=2,
        num_threads=1, total_steps=1_000_000, eval_every=0, checkpoint_every=1, seed=4,
        sdac=TINY_SDAC.replace('update_every: 100', 'update_every: 50'),
        task='{episode_length: 50}')
    kids = Children()
    try:
        kids.spawn('train_node', 'sdac_ros.nodes.train_node', params)
        _wait(lambda: len(re.findall(r'steps\s+[\d,]+\s+upd', kids.log('train_node'))) >= 2,
              240.0, 'two episode rounds', kids)
        kids.procs['train_node'][0].send_signal(signal.SIGKILL)
        kids.procs['train_node'][0].wait(timeout=10)
        first = kids.log('train_node')
        done = [int(s.replace(',', '')) for s in re.findall(r'steps\s+([\d,]+)\s+upd', first)]
        assert (run_dir / 'checkpoint.safetensors').is_file()
        kids.spawn('train_node_2', 'sdac_ros.nodes.train_node', params)
        _wait(lambda: 'resumed at' in kids.log('train_node_2'), 180.0, 'the resume', kids,
              allow=('train_node',))
        resumed = int(re.search(r'resumed at ([\d,]+) steps',
                                kids.log('train_node_2')).group(1).replace(',', ''))
        # the last round printed, or one checkpointed just before the kill
        assert resumed in done + [done[-1] + 100], (resumed, done)
        _wait(lambda: re.search(r'steps\s+' + f'{resumed + 100:,d}',
                                kids.log('train_node_2')) is not None, 180.0,
              'a round after the resume', kids, allow=('train_node',))
        code = _stop(kids.procs['train_node_2'][0], signal.SIGINT, timeout=120.0)
        assert code == 0, kids.log('train_node_2')[-3000:]
        assert 'stopped at the end of an episode round' in kids.log('train_node_2')
    finally:
        kids.close()
