"""Replay buffer: per-stream order, wrap-around, newest segments, never across the pointer."""
import numpy as np
import pytest
import torch

from sdac_ros.agent.replay import ReplayBuffer


def step_arrays(n, t, stream_ids, act_dim=1, k=1):
    """Transitions whose obs encode (stream, time) so order can be checked."""
    ids = np.asarray(stream_ids)
    obs = np.stack([ids * 1000.0 + t, np.broadcast_to(np.asarray(t, float), ids.shape)], 1)
    return dict(obs=obs, action=np.zeros((n, act_dim)), mu_logp=np.zeros(n),
                reward=ids * 1000.0 + t, costs=np.zeros((n, k)), terminated=np.zeros(n, bool),
                truncated=np.zeros(n, bool), next_obs=obs + np.array([0.0, 1.0]))


def test_fleet_steps_keep_order_and_wrap():
    buf = ReplayBuffer(2, 1, 1, capacity=30, num_streams=3)    # 10 steps per stream
    for t in range(25):
        buf.add(np.arange(3), **step_arrays(3, t, np.arange(3)))
    assert len(buf) == 30
    g = torch.Generator().manual_seed(0)
    batch = buf.sample_segments(200, 4, 0, generator=g)
    r = batch.reward.numpy()
    stream = np.floor(r / 1000)
    t = r - 1000 * stream
    assert np.all(np.diff(t, axis=1) == 1)                    # consecutive in time
    assert np.all(stream == stream[:, :1])                    # one stream per segment
    assert t.min() >= 15 and t.max() <= 24                    # only the 10 newest survive
    # every valid start of every stream is drawn sometimes; none spans the pointer
    assert set(np.unique(t[:, 0])) == set(range(15, 22))


def test_latest_segments_are_newest_first_round_robin():
    buf = ReplayBuffer(2, 1, 1, capacity=60, num_streams=3)
    for t in range(12):
        buf.add(np.arange(3), **step_arrays(3, t, np.arange(3)))
    batch = buf.sample_segments(5, 4, n_latest=4, generator=torch.Generator().manual_seed(1))
    r = batch.reward.numpy()
    # stream 0 newest, stream 1 newest, stream 2 newest, then stream 0's second newest
    np.testing.assert_array_equal(r[0], [8, 9, 10, 11])
    np.testing.assert_array_equal(r[1], [1008, 1009, 1010, 1011])
    np.testing.assert_array_equal(r[2], [2008, 2009, 2010, 2011])
    np.testing.assert_array_equal(r[3], [4, 5, 6, 7])
    assert batch.obs.shape == (5, 4, 2) and batch.costs.shape == (5, 4, 1)
    assert batch.terminated.dtype == torch.bool


def test_uneven_streams_from_segments():
    buf = ReplayBuffer(2, 1, 1, capacity=40, num_streams=2)   # 20 per stream
    for c in range(3):                                         # stream 0: 3 chunks of 10
        buf.add_segment(0, step_arrays(10, np.arange(10 * c, 10 * c + 10), [0] * 10))
    buf.add_segment(1, step_arrays(3, np.arange(3), [1] * 3))  # stream 1: only 3 steps
    assert buf.size.tolist() == [20, 3]
    batch = buf.sample_segments(50, 5, 0, generator=torch.Generator().manual_seed(2))
    r = batch.reward.numpy()
    assert np.all(r < 1000)                                    # stream 1 is too short for L=5
    assert np.all(np.diff(r, axis=1) == 1) and r.min() >= 10   # wrapped, in order
    with pytest.raises(ValueError, match='no stream'):
        buf.sample_segments(2, 21)


def test_gap_marks_truncation():
    buf = ReplayBuffer(2, 1, 1, capacity=20, num_streams=1)
    buf.add_segment(0, step_arrays(4, np.arange(4), [0] * 4))
    buf.add_segment(0, step_arrays(4, np.arange(10, 14), [0] * 4), continues=False)
    batch = buf.sample_segments(1, 8, 1)
    np.testing.assert_array_equal(batch.truncated[0].numpy(),
                                  [0, 0, 0, 1, 0, 0, 0, 0])


def test_independent_transitions_cover_every_stored_step_uniformly():
    buf = ReplayBuffer(2, 1, 1, capacity=30, num_streams=3)    # 10 steps per stream
    for t in range(25):
        buf.add(np.arange(3), **step_arrays(3, t, np.arange(3)))
    buf.add_segment(0, step_arrays(3, np.arange(25, 28), [0] * 3))   # stream 0 runs ahead
    draw = buf.sample_transitions(30_000, ('reward', 'obs'), torch.Generator().manual_seed(3))
    assert draw['obs'].shape == (30_000, 2) and draw['reward'].shape == (30_000,)
    r = draw['reward'].numpy()
    stream, t = np.floor(r / 1000), r % 1000
    # only the 10 newest steps of each stream survive the wrap; every one is drawn, evenly
    for s, newest in ((0, 27), (1, 24), (2, 24)):
        ts = t[stream == s]
        assert set(np.unique(ts)) == set(range(newest - 9, newest + 1))
        counts = np.bincount(ts.astype(int) - (newest - 9), minlength=10)
        assert counts.min() > 700 and counts.max() < 1300       # ≈ 1000 each
    # only each stream's 4 newest steps
    r = buf.sample_transitions(4_000, ('reward',), torch.Generator().manual_seed(4),
                               newest=4)['reward'].numpy()
    stream, t = np.floor(r / 1000), r % 1000
    for s, newest in ((0, 27), (1, 24), (2, 24)):
        assert set(np.unique(t[stream == s])) == set(range(newest - 3, newest + 1))
    big = buf.sample_transitions(3_000, ('reward',), torch.Generator().manual_seed(5),
                                 newest=1_000)['reward'].numpy()   # more than stored: all
    assert len(np.unique(big)) == 30
    with pytest.raises(ValueError, match='newest'):
        buf.sample_transitions(5, newest=0)
    with pytest.raises(ValueError, match='n must be'):
        buf.sample_transitions(0)
    with pytest.raises(ValueError, match='unknown keys'):
        buf.sample_transitions(5, ('obs', 'nope'))
    with pytest.raises(ValueError, match='empty'):
        ReplayBuffer(2, 1, 1, capacity=10).sample_transitions(5)


def test_segments_name_their_stream_and_transitions_keep_to_the_marked_streams():
    buf = ReplayBuffer(2, 1, 1, capacity=60, num_streams=3)    # 20 steps per stream
    for t in range(15):
        buf.add(np.arange(3), **step_arrays(3, t, np.arange(3)))
    batch = buf.sample_segments(30, 5, 6, generator=torch.Generator().manual_seed(6))
    assert batch.stream.shape == (30,) and batch.stream.dtype == torch.int64
    assert set(batch.stream.tolist()) == {0, 1, 2}
    np.testing.assert_array_equal(np.floor(batch.reward.numpy() / 1000),
                                  batch.stream.numpy()[:, None].repeat(5, 1))
    mask = torch.tensor([True, False, True])
    r = buf.sample_transitions(3_000, ('reward',), torch.Generator().manual_seed(7),
                               streams=mask)['reward'].numpy()
    counts = np.bincount(np.floor(r / 1000).astype(int), minlength=3)
    assert counts[1] == 0 and 1300 < counts[0] < 1700          # the two marked, evenly
    r = buf.sample_transitions(500, ('reward',), torch.Generator().manual_seed(8), newest=3,
                               streams=torch.tensor([False, True, False]))['reward'].numpy()
    assert set(np.unique(r)) == {1012.0, 1013.0, 1014.0}
    for bad in (torch.tensor([True, False]), torch.tensor([1, 0, 1])):
        with pytest.raises(ValueError, match='bool mask of shape'):
            buf.sample_transitions(5, streams=bad)
    empty = ReplayBuffer(2, 1, 1, capacity=20, num_streams=2)
    empty.add([0], **step_arrays(1, 0, [0]))
    with pytest.raises(ValueError, match='empty in the selected streams'):
        empty.sample_transitions(5, streams=torch.tensor([False, True]))


def test_bad_input():
    buf = ReplayBuffer(2, 1, 1, capacity=10, num_streams=2)
    arrays = step_arrays(2, 0, [0, 1])
    with pytest.raises(ValueError, match='stream ids'):
        buf.add([0, 2], **arrays)
    with pytest.raises(ValueError, match='distinct'):
        buf.add([1, 1], **arrays)
    bad = dict(arrays, costs=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="'costs'.*\\(2, 1\\)"):
        buf.add([0, 1], **bad)
    with pytest.raises(ValueError, match='missing'):
        buf.add([0, 1], **{k: v for k, v in arrays.items() if k != 'next_obs'})
    with pytest.raises(ValueError, match='capacity'):
        ReplayBuffer(2, 1, 1, capacity=1, num_streams=2)
