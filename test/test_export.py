"""Export: TorchScript and ONNX give the same actions as the Python policy."""
import importlib.util

import numpy as np
import pytest
import torch

from sdac_ros.agent import SDAC, SDACConfig, Policy
from sdac_ros.training.export import export_onnx, export_torchscript


@pytest.fixture(scope='module')
def policy():
    torch.manual_seed(0)
    cfg = SDACConfig.preset('fast', actor_hidden=(32, 32), critic_hidden=(16, 16),
                             cost_limits=(0.025,))
    agent = SDAC(20, 4, 1, cfg, num_streams=1)
    # non-trivial normaliser statistics, so the export must apply them
    agent.normalizer.update(np.random.default_rng(0).normal(2.0, 3.0, size=(500, 20)))
    return Policy.from_tensors(agent.export_policy())


def test_torchscript_matches(policy, tmp_path):
    path = export_torchscript(policy, tmp_path / 'p.pt')
    module = torch.jit.load(str(path))
    obs = np.random.default_rng(1).normal(2.0, 3.0, size=(64, 20)).astype(np.float32)
    expected = policy.act(obs, deterministic=True)
    got = module(torch.from_numpy(obs)).numpy()
    np.testing.assert_allclose(got, expected, atol=1e-6)
    assert np.abs(expected).max() > 1e-4        # the comparison is not between zeros


@pytest.mark.skipif(importlib.util.find_spec('onnx') is None, reason='onnx not installed')
def test_onnx_graph_is_valid(policy, tmp_path):
    import onnx
    path = export_onnx(policy, tmp_path / 'p.onnx')
    model = onnx.load(str(path))
    onnx.checker.check_model(model)
    if importlib.util.find_spec('onnxruntime') is not None:
        import onnxruntime as ort
        obs = np.random.default_rng(2).normal(size=(8, 20)).astype(np.float32)
        sess = ort.InferenceSession(str(path))
        got = sess.run(None, {'obs': obs})[0]
        np.testing.assert_allclose(got, policy.act(obs, deterministic=True), atol=1e-5)
    else:
        from onnx.reference import ReferenceEvaluator
        obs = np.random.default_rng(2).normal(size=(8, 20)).astype(np.float32)
        got = ReferenceEvaluator(model).run(None, {'obs': obs})[0]
        np.testing.assert_allclose(got, policy.act(obs, deterministic=True), atol=1e-5)
