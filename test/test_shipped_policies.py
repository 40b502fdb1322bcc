"""Every shipped policy in policies/ loads, names a known robot, has its card, and reproduces
the card's evaluation table (`sdac-eval`: 20 episodes × 500 steps, seed 12345)."""
from __future__ import annotations

import re

import pytest

from sim_bridge.paths import policies_dir
from sim_bridge.robot import known_robots

SHIPPED = sorted(p.stem for p in policies_dir().glob('*.safetensors'))


def _card_value(card: str, metric: str) -> float:
    m = re.search(rf'^\| {re.escape(metric)} \| ([-0-9.]+) \|', card, re.M)
    assert m, f'card has no row {metric!r}'
    return float(m.group(1))


def test_mini_cheetah_is_shipped():
    assert 'mini_cheetah' in SHIPPED


@pytest.mark.parametrize('name', SHIPPED)
def test_shipped_policy_reproduces_its_card(name):
    from sdac_ros.agent import Policy
    from sdac_ros.training.evaluate import evaluate

    path = policies_dir() / f'{name}.safetensors'
    card = (policies_dir() / f'{name}.md').read_text()
    policy = Policy.from_file(path)
    assert policy.info['robot'] == name and name in known_robots()
    res = evaluate(lambda o: policy.act(o, deterministic=True), robot=name, seed=12345,
                   task_overrides=policy.info.get('task', {}))
    # the same machine reproduces the table exactly; allow for another CPU's float rounding
    assert res.rms_vx == pytest.approx(_card_value(card, 'RMS v_x − v_x^cmd (m/s)'), abs=0.02)
    assert res.fall_rate == pytest.approx(_card_value(card, 'fall rate'), abs=0.051)
    for cname, rate in zip(res.cost_names, res.cost_rates):
        assert rate == pytest.approx(_card_value(card, f'cost rate {cname}'), abs=0.01)
    holds = re.search(r'^\| every cost limit holds \| (yes|no) \|', card, re.M).group(1)
    assert res.limits_met == (holds == 'yes')
    walks = res.safe and res.rms_vx < 0.25
    assert ('INTERIM' not in card) == walks     # the card's status says what the table shows
