"""Checkpoints (exact resume, damage detection) and the inference Policy blob."""
import numpy as np
import pytest
import torch
from torch.nn.utils import parameters_to_vector

from sdac_ros.agent import SDAC, Policy, SDACConfig
from sdac_ros.agent.checkpoint import CheckpointError

torch.set_num_threads(1)
OBS, ACT, K, STREAMS = 4, 2, 1, 3


def config(**over):
    base = dict(actor_hidden=(16, 16), critic_hidden=(16, 16), batch_size=120, latest_steps=40,
                segment_length=20, critic_epochs=2, random_start_steps=60, update_every=60,
                replay_size=600, cost_limits=(0.1,), n_atoms=5, n_target_atoms=10,
                critic_minibatch=50)
    base.update(over)
    return SDACConfig.from_dict(base)


def run(agent, steps, seed):
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs = rng.normal(size=(STREAMS, OBS))
        a, logp = agent.act(obs)
        agent.observe(np.arange(STREAMS), obs, a, logp, rng.normal(size=STREAMS),
                      rng.random((STREAMS, K)), rng.random(STREAMS) < 0.02,
                      rng.random(STREAMS) < 0.02, rng.normal(size=(STREAMS, OBS)))


def flat(agent):
    return torch.cat([parameters_to_vector(agent.actor.parameters()),
                      parameters_to_vector(agent.critics.parameters())]).detach()


@pytest.mark.parametrize('over', [{}, {'entropy': 'adaptive'}])
def test_resume_is_bit_identical(tmp_path, over):
    agent = SDAC(OBS, ACT, K, config(**over), num_streams=STREAMS)
    run(agent, 60, seed=0)
    agent.update()
    path = tmp_path / 'agent.safetensors'
    agent.save(path)
    assert [p.name for p in tmp_path.iterdir()] == ['agent.safetensors']   # no temp left
    run(agent, 30, seed=1)
    stats_a = agent.update()
    act_a = agent.act(np.ones((2, OBS)))

    resumed = SDAC.load(path)
    assert resumed.total_steps == 180 and resumed.num_updates == 1
    run(resumed, 30, seed=1)
    stats_b = resumed.update()
    act_b = resumed.act(np.ones((2, OBS)))
    assert torch.equal(flat(agent), flat(resumed))                         # bit-identical
    for pa, pb in zip(agent.critic_opt.state.values(), resumed.critic_opt.state.values()):
        assert torch.equal(pa['exp_avg_sq'], pb['exp_avg_sq'])
    np.testing.assert_array_equal(act_a[0], act_b[0])
    assert stats_a['J'] == stats_b['J'] and stats_a['critic_loss/reward'] == \
        stats_b['critic_loss/reward']
    assert agent.beta == resumed.beta
    np.testing.assert_array_equal(agent.normalizer.mean, resumed.normalizer.mean)


def test_checkpoint_without_replay(tmp_path):
    agent = SDAC(OBS, ACT, K, config(), num_streams=STREAMS)
    run(agent, 30, seed=0)
    agent.save(tmp_path / 'a.st', include_replay=False)
    small = (tmp_path / 'a.st').stat().st_size
    agent.save(tmp_path / 'b.st')
    assert small < (tmp_path / 'b.st').stat().st_size
    loaded = SDAC.load(tmp_path / 'a.st')
    assert len(loaded.replay) == 0 and loaded.total_steps == 90
    assert torch.equal(flat(agent), flat(loaded))


def test_damaged_files_are_rejected(tmp_path):
    agent = SDAC(OBS, ACT, K, config(), num_streams=STREAMS)
    run(agent, 10, seed=0)
    path = tmp_path / 'a.st'
    agent.save(path)
    data = path.read_bytes()
    flipped = bytearray(data)
    flipped[-100] ^= 0xFF                                    # one bit pattern in the tensors
    (tmp_path / 'flip.st').write_bytes(bytes(flipped))
    with pytest.raises(CheckpointError, match='hash mismatch'):
        SDAC.load(tmp_path / 'flip.st')
    (tmp_path / 'cut.st').write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match='truncated|corrupt'):
        SDAC.load(tmp_path / 'cut.st')
    (tmp_path / 'junk.st').write_bytes(b'not a checkpoint at all')
    with pytest.raises(ValueError):
        SDAC.load(tmp_path / 'junk.st')
    (tmp_path / 'empty.st').write_bytes(b'')
    with pytest.raises(ValueError, match='not a safetensors'):
        SDAC.load(tmp_path / 'empty.st')
    with pytest.raises(FileNotFoundError):
        SDAC.load(tmp_path / 'missing.st')
    Policy.from_tensors(agent.export_policy()).save(tmp_path / 'policy.st')
    with pytest.raises(ValueError, match='not an SDAC agent'):
        SDAC.load(tmp_path / 'policy.st')


def test_a_checkpoint_older_than_an_architecture_field_restores_with_its_default(tmp_path):
    """critic_layer_norm came later: a checkpoint whose config lacks it is a plain-ReLU one."""
    from sdac_ros.agent import checkpoint as ckpt
    agent = SDAC(OBS, ACT, K, config(), num_streams=STREAMS)
    tensors, meta = agent.state(True)
    del meta['config']['critic_layer_norm']
    ckpt.save_file(tmp_path / 'old.st', tensors, meta)
    loaded = SDAC.load(tmp_path / 'old.st')
    assert loaded.cfg.critic_layer_norm is False and not loaded.critics.layer_norm
    same = SDAC(OBS, ACT, K, config(seed=5), num_streams=STREAMS)
    same.restore(tmp_path / 'old.st')
    assert torch.equal(flat(same), flat(agent))
    normed = SDAC(OBS, ACT, K, config(critic_layer_norm=True), num_streams=STREAMS)
    with pytest.raises(ValueError, match='critic_layer_norm'):
        normed.restore(tmp_path / 'old.st')


def test_restore_into_mismatched_agent(tmp_path):
    agent = SDAC(OBS, ACT, K, config(), num_streams=STREAMS)
    agent.save(tmp_path / 'a.st')
    other = SDAC(OBS, ACT, K, config(critic_hidden=(8, 8)), num_streams=STREAMS)
    with pytest.raises(ValueError, match='critic_hidden'):
        other.restore(tmp_path / 'a.st')
    other = SDAC(OBS + 1, ACT, K, config(), num_streams=STREAMS)
    with pytest.raises(ValueError, match='obs_dim'):
        other.restore(tmp_path / 'a.st')
    other = SDAC(OBS, ACT, K, config(critic_layer_norm=True), num_streams=STREAMS)
    with pytest.raises(ValueError, match='critic_layer_norm'):
        other.restore(tmp_path / 'a.st')
    same = SDAC(OBS, ACT, K, config(seed=5), num_streams=STREAMS)
    same.restore(tmp_path / 'a.st')
    assert torch.equal(flat(same), flat(agent))


def test_policy_export_bytes_and_file(tmp_path):
    agent = SDAC(OBS, ACT, K, config(random_start_steps=0), num_streams=STREAMS)
    run(agent, 40, seed=0)
    policy = Policy.from_tensors(agent.export_policy())
    obs = np.random.default_rng(3).normal(size=(5, OBS))
    np.testing.assert_allclose(policy.act(obs), agent.act(obs, deterministic=True)[0],
                               rtol=1e-6, atol=1e-6)
    assert policy.act(obs[0]).shape == (ACT,)
    assert policy.metadata == {'kind': 'sdac_policy', 'obs_dim': OBS, 'act_dim': ACT,
                               'hidden': [16, 16], 'info': {}}
    # facts carried with the weights (robot, task settings) survive bytes and files
    tagged = Policy.from_tensors(agent.export_policy(), info={'robot': 'r', 'task': {'a': 1}})
    assert Policy.from_bytes(tagged.to_bytes()).info == {'robot': 'r', 'task': {'a': 1}}
    blob = policy.to_bytes()
    again = Policy.from_bytes(blob)
    np.testing.assert_array_equal(again.act(obs), policy.act(obs))
    policy.save(tmp_path / 'p.st')
    np.testing.assert_array_equal(Policy.from_file(tmp_path / 'p.st').act(obs), policy.act(obs))
    # live weight swap: same architecture fine, another architecture refused
    again.load_bytes(blob)
    other = SDAC(OBS, ACT, K, config(actor_hidden=(8, 8)), num_streams=STREAMS)
    with pytest.raises(ValueError, match='do not match the network'):
        again.load_bytes(Policy.from_tensors(other.export_policy()).to_bytes())
    with pytest.raises(ValueError):
        Policy.from_bytes(b'\x00' * 64)
    with pytest.raises(ValueError, match='obs'):
        policy.act(np.zeros((2, OBS + 1)))
    tensors = agent.export_policy()
    tensors['obs_norm.mean'] = torch.zeros(OBS + 2)
    with pytest.raises(ValueError, match='obs_norm.mean'):
        Policy.from_tensors(tensors)
    with pytest.raises(FileNotFoundError):
        Policy.from_file(tmp_path / 'none.st')
    # a full agent checkpoint also yields its policy
    agent.save(tmp_path / 'agent.st')
    from_agent = Policy.from_file(tmp_path / 'agent.st')
    np.testing.assert_array_equal(from_agent.act(obs), policy.act(obs))


def test_policy_export_keeps_the_normaliser_floor(tmp_path):
    """obs_norm_min_std reaches the policy file both ways (export_policy and a policy read
    from an agent checkpoint), and an --init-policy warm start keeps it."""
    agent = SDAC(OBS, ACT, K, config(random_start_steps=0, obs_norm_min_std=1.0),
                 num_streams=STREAMS)
    run(agent, 40, seed=0)
    assert (agent.normalizer.std >= 1.0).all() and (agent.normalizer.std == 1.0).any()
    exported = agent.export_policy()['obs_norm.std'].numpy()
    np.testing.assert_allclose(exported, agent.normalizer.std, rtol=1e-6)
    agent.save(tmp_path / 'agent.st')
    from_agent = Policy.from_file(tmp_path / 'agent.st')
    obs = np.random.default_rng(4).normal(size=(5, OBS))
    np.testing.assert_allclose(from_agent.act(obs), agent.act(obs, deterministic=True)[0],
                               rtol=1e-6, atol=1e-6)
    warm = SDAC(OBS, ACT, K, config(random_start_steps=0, obs_norm_min_std=1.0),
                num_streams=STREAMS)
    warm.load_policy(agent.export_policy())
    np.testing.assert_allclose(warm.normalizer.std, agent.normalizer.std, rtol=1e-6)
