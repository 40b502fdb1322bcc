"""Running observation normaliser: batched Welford, freezing, clipping, persistence."""
import numpy as np
import pytest
import torch

from sdac_ros.agent.normalizer import RunningNormalizer


def test_batched_updates_match_numpy():
    rng = np.random.default_rng(0)
    data = rng.normal(3.0, [1.0, 5.0, 0.1], size=(1000, 3))
    norm = RunningNormalizer(3)
    for chunk in np.array_split(data, [1, 7, 300, 301, 999]):
        norm.update(chunk)
    assert norm.count == 1000
    np.testing.assert_allclose(norm.mean, data.mean(0), rtol=1e-12)
    np.testing.assert_allclose(norm.var, data.var(0), rtol=1e-10)
    x = torch.tensor(data[:5], dtype=torch.float32)
    expected = (data[:5] - data.mean(0)) / np.sqrt(data.var(0) + 1e-8)
    np.testing.assert_allclose(norm.normalize(x).numpy(), expected, rtol=1e-5, atol=1e-5)


def test_freeze_and_clip():
    norm = RunningNormalizer(1, clip=2.0, freeze_after=10)
    norm.update(np.zeros((6, 1)))
    norm.update(np.ones((6, 1)))              # only 4 of these count
    assert norm.count == 10 and norm.frozen
    assert norm.mean[0] == pytest.approx(0.4)
    norm.update(np.full((50, 1), 100.0))      # frozen: ignored
    assert norm.mean[0] == pytest.approx(0.4)
    assert float(norm.normalize(torch.tensor([[1e6]]))) == 2.0
    assert float(norm.normalize(torch.tensor([[-1e6]]))) == -2.0


def test_disabled_is_identity_and_state_round_trip():
    off = RunningNormalizer(2, enabled=False)
    off.update(np.ones((3, 2)))
    x = torch.randn(4, 2)
    assert torch.equal(off.normalize(x), x)
    norm = RunningNormalizer(2)
    norm.update(np.random.default_rng(1).normal(size=(20, 2)))
    other = RunningNormalizer(2)
    other.load_state_tensors(norm.state_tensors('n.'), 'n.')
    assert other.count == 20
    np.testing.assert_array_equal(other.mean, norm.mean)
    with pytest.raises(ValueError, match='expects'):
        norm.update(np.zeros((3, 5)))
    with pytest.raises(ValueError, match='shape'):
        RunningNormalizer(3).load_state_tensors(norm.state_tensors('n.'), 'n.')


def test_min_std_floors_barely_varying_features():
    """A feature with std 0.006 is divided by the floor (0.05), not by 0.006; a feature that
    varies more than the floor keeps its own std; 0 (the default) floors nothing."""
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.normal(0.0, 0.006, 5000), rng.normal(0.0, 2.0, 5000)])
    plain, floored = RunningNormalizer(2), RunningNormalizer(2, min_std=0.05)
    plain.update(x)
    floored.update(x)
    assert plain.std[0] == pytest.approx(0.006, rel=0.05)
    assert floored.std[0] == 0.05
    assert floored.std[1] == pytest.approx(plain.std[1])
    dev = torch.tensor([[plain.mean[0] + 0.06, plain.mean[1]]], dtype=torch.float64)
    assert float(plain.normalize(dev)[0, 0]) == 10.0                 # clipped
    assert float(floored.normalize(dev)[0, 0]) == pytest.approx(1.2, rel=1e-3)
    for bad in (-0.1, float('nan'), float('inf')):
        with pytest.raises(ValueError, match='min_std'):
            RunningNormalizer(1, min_std=bad)
