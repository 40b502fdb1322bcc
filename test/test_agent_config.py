"""SDACConfig: paper defaults, presets, validation, dict/YAML round trips."""
import dataclasses

import pytest

from sdac_ros.agent import PRESETS, SDACConfig


def test_paper_defaults():
    c = SDACConfig.preset('paper')
    assert c == SDACConfig()
    assert (c.gamma, c.trust_region_eps, c.replay_size, c.critic_lr, c.td_lambda) == \
        (0.99, 0.001, 100_000, 3e-4, 0.97)
    assert (c.entropy_coef, c.n_atoms, c.n_target_atoms, c.risk_level) == (0.001, 25, 50, 1.0)
    assert c.n_target_atoms == c.n_critics * c.n_atoms
    assert c.critic_hidden == c.actor_hidden == (512, 512)
    assert (c.critic_epochs, c.grad_clip, c.batch_size, c.latest_steps) == (20, 1.0, 10_000, 1000)
    assert (c.update_every, c.random_start_steps, c.cg_iters, c.cg_damping) == \
        (1000, 10_000, 10, 0.01)
    assert c.line_search_decay == 0.8 and c.line_search_max_iters >= 1
    assert c.d == pytest.approx((2.5, 2.5, 40.0))                # [0.025, 0.025, 0.4]/(1 − γ)
    assert c.zeta == pytest.approx(2.5)                         # min_k d_k
    assert c.distributional and c.surrogate == 'q' and c.risk == 'mean_std'


def test_every_field_documented():
    import ast
    import inspect

    from sdac_ros.agent import config as mod
    tree = ast.parse(inspect.getsource(mod.SDACConfig))
    body = tree.body[0].body
    documented = {stmt.target.id for stmt, nxt in zip(body, body[1:])
                  if isinstance(stmt, ast.AnnAssign) and isinstance(nxt, ast.Expr)
                  and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str)}
    assert documented == {f.name for f in dataclasses.fields(SDACConfig)}


def test_fast_preset_keeps_the_method():
    fast, paper = SDACConfig.preset('fast'), SDACConfig.preset('paper')
    assert fast.critic_hidden[0] < paper.critic_hidden[0]
    assert fast.critic_epochs < paper.critic_epochs and fast.batch_size < paper.batch_size
    for name in ('gamma', 'td_lambda', 'trust_region_eps', 'n_atoms', 'n_target_atoms',
                 'distributional', 'surrogate', 'risk_level', 'cost_limits'):
        assert getattr(fast, name) == getattr(paper, name), name
    assert set(PRESETS) >= {'paper', 'fast'}
    with pytest.raises(KeyError, match='unknown SDAC preset'):
        SDACConfig.preset('turbo')


def test_dict_round_trip_and_unknown_key():
    c = SDACConfig.preset('fast', seed=3, cost_limits=(0.1,))
    assert SDACConfig.from_dict(c.to_dict()) == c
    assert SDACConfig.from_json(c.to_json()) == c
    with pytest.raises(KeyError, match='critic_widht'):
        SDACConfig.from_dict({'critic_widht': 3})


@pytest.mark.parametrize('key,value,match', [
    ('risk_level', 0.0, 'α'), ('risk_level', 1.5, 'α'), ('trust_region_eps', 0.0, 'ε'),
    ('trust_region_eps', -1e-3, 'ε'), ('gamma', 1.0, 'gamma'), ('td_lambda', 1.2, 'td_lambda'),
    ('risk', 'var', 'risk'), ('entropy', 'auto', 'entropy'), ('surrogate', 'a', 'surrogate'),
    ('device', 'tpu', 'device'), ('batch_size', 1050, 'multiple'), ('n_atoms', 0, 'n_atoms'),
    ('critic_hidden', [], 'critic_hidden'), ('critic_lr', 'fast', 'critic_lr'),
    ('distributional', 1, 'distributional'), ('critic_epochs', 2.5, 'critic_epochs'),
    ('cost_limits', [0.1, -1], 'cost_limits'), ('fisher_subsample', 0.0, 'fisher'),
    ('obs_norm_min_std', -0.01, 'obs_norm_min_std'), ('reach_fraction', 0.0, 'reach_fraction'),
    ('reach_fraction', 1.5, 'reach_fraction'),
])
def test_validation(key, value, match):
    with pytest.raises(ValueError, match=match):
        SDACConfig.from_dict({key: value})


def test_yaml_presets(tmp_path):
    path = tmp_path / 'sdac.yaml'
    path.write_text('presets:\n'
                    '  paper: {}\n'
                    '  fast:\n    critic_epochs: 3\n'
                    '  tiny:\n    inherit: fast\n    actor_hidden: [32, 32]\n'
                    '  broken:\n    critic_epoks: 3\n')
    assert SDACConfig.from_yaml(path, 'paper') == SDACConfig()
    fast = SDACConfig.from_yaml(path, 'fast')
    assert fast.critic_epochs == 3 and fast.critic_hidden == (256, 256)   # on top of built-in
    tiny = SDACConfig.from_yaml(path, 'tiny')
    assert tiny.actor_hidden == (32, 32) and tiny.critic_epochs == 3
    with pytest.raises(KeyError, match='critic_epoks'):
        SDACConfig.from_yaml(path, 'broken')
    with pytest.raises(KeyError, match='no preset'):
        SDACConfig.from_yaml(path, 'nope')
    with pytest.raises(FileNotFoundError):
        SDACConfig.from_yaml(tmp_path / 'missing.yaml')
