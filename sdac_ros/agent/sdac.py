"""The SDAC agent: acting, storing transitions, the update, checkpoints.

One update (every `update_every` environment steps):
1. sample a batch: the latest steps + random contiguous replay segments, (B, L, ...);
   (the policy step may instead use `policy_states` independent replay states, and may
   leave out streams that are not the policy's own: set_policy_streams);
2. TD(λ) target distributions (Algorithm 1) for all K + 1 signals, with target atoms
   Z(s_{t+1}, a' ~ π) from the current critics (both critics pooled) and ρ_t = π/μ;
3. critic epochs: quantile regression (pinball) of the M atoms against the M' target atoms
   (Adam, per-signal gradient-norm clip);
4. policy step: Q-form surrogates (method.md "Surrogates") with ε fixed for the update,
   g = ∇J, B = [∇F_k], the trust-region direction (trust_region.policy_direction) and a
   backtracking line search on the real J, F_k and KL;
5. entropy coefficient: fixed, or SAC-style adaptive.
"""
from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import torch
from torch.nn.utils import parameters_to_vector, vector_to_parameters

from sdac_ros.agent import checkpoint as ckpt
from sdac_ros.agent import trust_region as tr
from sdac_ros.agent.config import ARCHITECTURE_FIELDS, SDACConfig
from sdac_ros.agent.networks import (Actor, QuantileCritics, gaussian_kl, quantile_regression_loss,
                                     quantile_taus, squashed_log_prob)
from sdac_ros.agent.normalizer import RunningNormalizer
from sdac_ros.agent.replay import ReplayBuffer
from sdac_ros.agent.risk import risk_measure, sigma_alpha
from sdac_ros.agent.td_lambda import td_lambda_returns, td_lambda_targets

__all__ = ['SDAC', 'PolicySurrogates', 'STEP_KINDS', 'live_transitions', 'resolve_device']

#: policy-step kinds reported one-hot in the stats as 'step/<kind>'
STEP_KINDS = ('trust_region', 'recovery', 'none')
#: the one-hot stats of an update that takes no policy step
NO_STEP = {f'step/{kind}': float(kind == 'none') for kind in STEP_KINDS}
_VAR_FLOOR = 1e-12
_ATANH_LIMIT = 1.0 - 1e-6


@dataclass
class PolicySurrogates:
    """The linearised policy problem of one update (see SDAC.policy_surrogates)."""

    g: torch.Tensor          # (P,) ∇J at ψ_old
    B: torch.Tensor          # (P, K) [∇F_1 … ∇F_K] at ψ_old
    J0: float                # J(ψ_old)
    F0: np.ndarray           # (K,) F_k(ψ_old)
    params0: torch.Tensor    # (P,) ψ_old flattened (parameters_to_vector order)
    evaluate: Callable[[torch.Tensor], tuple[float, np.ndarray, float]]
    """flat params → (J, F (K,), mean KL(π_old‖π)); leaves the actor at those params."""


def live_transitions(obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
    """(N,) bool: True where a transition is live, i.e. its next observation differs from
    its observation in some entry (raw, before normalisation). A frozen transition (a fallen
    robot, repeated until its episode ends) has s' = s bit for bit."""
    return (obs != next_obs).any(dim=-1)


def resolve_device(device: str | torch.device | None) -> torch.device:
    """'auto' → cuda when available, else cpu; 'cuda' without a GPU → ValueError."""
    name = 'auto' if device is None else str(device)
    if name == 'auto':
        return torch.device('cuda' if torch.cuda.is_available() else 'cpu')
    if name.startswith('cuda') and not torch.cuda.is_available():
        raise ValueError(f'device {name!r} requested but CUDA is not available')
    try:
        return torch.device(name)
    except RuntimeError:
        raise ValueError(f"device must be 'auto', 'cpu' or 'cuda', got {name!r}") from None


class SDAC:
    """Safe Distributional Actor-Critic.

    Args:
        obs_dim, act_dim, num_costs: problem sizes (K = num_costs ≥ 0).
        config: SDACConfig (default: the paper's). `cost_limits` must have K entries.
        num_streams: parallel trajectories stored in the replay (envs or remote actors).
        device: overrides config.device ('auto' | 'cpu' | 'cuda').
    """

    def __init__(self, obs_dim: int, act_dim: int, num_costs: int,
                 config: SDACConfig | None = None, num_streams: int = 1,
                 device: str | torch.device | None = None) -> None:
        cfg = config if config is not None else SDACConfig()
        if not isinstance(cfg, SDACConfig):
            raise ValueError(f'config must be an SDACConfig, got {type(cfg).__name__}')
        cfg.validate()
        for name, v, lo in (('obs_dim', obs_dim, 1), ('act_dim', act_dim, 1),
                            ('num_costs', num_costs, 0), ('num_streams', num_streams, 1)):
            if int(v) != v or v < lo:
                raise ValueError(f'{name} must be an integer >= {lo}, got {v}')
        if len(cfg.cost_limits) != num_costs:
            raise ValueError(f'config.cost_limits has {len(cfg.cost_limits)} entries, but '
                             f'num_costs = {num_costs}')
        self.cfg = cfg
        self.obs_dim, self.act_dim, self.num_costs = int(obs_dim), int(act_dim), int(num_costs)
        self.num_streams = int(num_streams)
        self.num_signals = self.num_costs + 1
        self.device = resolve_device(device if device is not None else cfg.device)
        if cfg.torch_threads is not None:
            torch.set_num_threads(cfg.torch_threads)
        # private random streams (saved in checkpoints): torch, numpy, python
        self._gen = torch.Generator(device='cpu').manual_seed(cfg.seed)
        self._np_rng = np.random.default_rng(cfg.seed)
        self._py_rng = random.Random(cfg.seed)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(cfg.seed)
            self.actor = Actor(obs_dim, act_dim, cfg.actor_hidden, cfg.log_std_min,
                               cfg.log_std_max, cfg.init_log_std, cfg.actor_head_gain)
            n_out = cfg.n_atoms if cfg.distributional else 1
            self.critics = QuantileCritics(obs_dim, act_dim, self.num_signals, cfg.n_critics,
                                           n_out, cfg.critic_hidden, cfg.critic_layer_norm)
        self.actor.to(self.device)
        self.critics.to(self.device)
        self.critic_opt = torch.optim.Adam(self.critics.parameters(), lr=cfg.critic_lr)
        self.taus = quantile_taus(n_out, device=self.device)
        # entropy coefficient β (adaptive: Adam on log β)
        self.log_beta: torch.Tensor | None = None
        self.beta_opt: torch.optim.Optimizer | None = None
        if cfg.entropy == 'adaptive':
            self.log_beta = torch.tensor(math.log(cfg.entropy_coef), requires_grad=True)
            self.beta_opt = torch.optim.Adam([self.log_beta], lr=cfg.entropy_lr)
        self.target_entropy = (float(cfg.target_entropy) if cfg.target_entropy is not None
                               else -float(act_dim))
        self.normalizer = RunningNormalizer(obs_dim, cfg.obs_clip, cfg.obs_norm_freeze_after,
                                            cfg.obs_normalize, min_std=cfg.obs_norm_min_std)
        self.replay = ReplayBuffer(obs_dim, act_dim, num_costs, cfg.replay_size, num_streams)
        self.d = torch.tensor(cfg.d, dtype=torch.float64)
        self.total_steps = 0          # transitions observed (all streams)
        self.num_updates = 0
        self.last_update_step = 0
        #: streams whose states enter the policy step (bool (num_streams,)); None = every
        #: stream. A run setting, not saved: see set_policy_streams.
        self.policy_streams: torch.Tensor | None = None
        #: a simulated test of each policy step (set_step_check); None = none (the paper)
        self.step_check: Callable[[SDAC], int] | None = None

    # --- properties ---------------------------------------------------------------------------
    @property
    def beta(self) -> float:
        """Current entropy coefficient β (a fixed β is the config's entropy_coef)."""
        if self.log_beta is not None:
            return float(self.log_beta.detach().exp())
        return float(self.cfg.entropy_coef)

    # --- input checks -------------------------------------------------------------------------
    @staticmethod
    def _array(name: str, value: Any, shape: tuple[int, ...], finite: bool = True) -> np.ndarray:
        arr = np.asarray(value)
        if arr.shape != shape:
            raise ValueError(f'{name}: expected shape {shape}, got {arr.shape}')
        if finite:
            try:
                arr = arr.astype(np.float64, copy=False)
            except (TypeError, ValueError):
                raise ValueError(f'{name}: expected numbers, got dtype {arr.dtype}') from None
            bad = ~np.isfinite(arr)
            if bad.any():
                first = tuple(int(i) for i in np.argwhere(bad)[0])
                raise ValueError(f'{name} contains NaN/inf (first at index {first})')
        return arr

    @staticmethod
    def _flags(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
        arr = np.asarray(value)
        if arr.shape != shape:
            raise ValueError(f'{name}: expected shape {shape}, got {arr.shape}')
        if arr.dtype != np.bool_:
            if not np.all(np.isin(arr, (0, 1))):
                raise ValueError(f'{name} must be boolean (0/1)')
            arr = arr.astype(bool)
        return arr

    def _check_transitions(self, n: int, obs, action, mu_logp, reward, costs, terminated,
                           truncated, next_obs) -> dict[str, np.ndarray]:
        out = {
            'obs': self._array('obs', obs, (n, self.obs_dim)),
            'action': self._array('action', action, (n, self.act_dim)),
            'mu_logp': self._array('mu_logp', mu_logp, (n,)),
            'reward': self._array('reward', reward, (n,)),
            'costs': self._array('costs', costs, (n, self.num_costs)),
            'terminated': self._flags('terminated', terminated, (n,)),
            'truncated': self._flags('truncated', truncated, (n,)),
            'next_obs': self._array('next_obs', next_obs, (n, self.obs_dim)),
        }
        if np.any(np.abs(out['action']) > 1.0 + 1e-6):
            raise ValueError('action: values must lie in [-1, 1]')
        return out

    # --- acting -------------------------------------------------------------------------------
    def act(self, obs: Any, deterministic: bool = False, log_std_offset: Any = None,
            mean_push: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Actions for a batch of observations (N, obs_dim) → a (N, A) float32, log μ(a|s) (N,).

        Before `random_start_steps` (and unless deterministic) actions are uniform on
        [−1, 1]^A with log μ = −A·log 2. log_std_offset: None, or (N,) values Δ_i ≥ 0 added
        to row i's log σ for a wider behaviour noise (TrainConfig.explorers); log μ is then
        that wider distribution's. mean_push: None, or (N,) values η_i ≥ 0: row i's
        pre-tanh mean moves by η_i along the unit ascent of the reward critics' mean,
        u_i = m_i + η_i·ĝ_i with ĝ = ∇_u Q̄_R(s, tanh u)/‖·‖ at u = m (TrainConfig.
        explorer_push); log μ is then that shifted distribution's. Deterministic actions
        ignore both.
        """
        arr = np.asarray(obs)
        if arr.ndim != 2:
            raise ValueError(f'obs: expected shape (N, {self.obs_dim}), got {arr.shape}')
        arr = self._array('obs', arr, (arr.shape[0], self.obs_dim))
        n = arr.shape[0]
        offset = None
        if log_std_offset is not None:
            offset = self._array('log_std_offset', log_std_offset, (n,))
            if (offset < 0).any():
                raise ValueError('log_std_offset must be >= 0 (a wider behaviour noise)')
        push = None
        if mean_push is not None:
            push = self._array('mean_push', mean_push, (n,))
            if (push < 0).any():
                raise ValueError('mean_push must be >= 0 (a step along the reward ascent)')
        if not deterministic and self.total_steps < self.cfg.random_start_steps:
            a = torch.rand(n, self.act_dim, generator=self._gen) * 2.0 - 1.0
            logp = torch.full((n,), -self.act_dim * math.log(2.0))
            return a.numpy().astype(np.float32), logp.numpy().astype(np.float32)
        with torch.no_grad():
            obs_n = self.normalizer.normalize(torch.as_tensor(arr, dtype=torch.float32,
                                                              device=self.device))
            mean, log_std = self.actor.dist_params(obs_n)
            if push is not None and not deterministic and (push > 0).any():
                rows = torch.as_tensor(push > 0, device=self.device)   # the pushed rows only
                eta = torch.as_tensor(push[push > 0], dtype=mean.dtype, device=self.device)
                mean = mean.clone()
                mean[rows] += eta[:, None] * self._reward_ascent(obs_n[rows], mean[rows])
            if offset is not None and not deterministic:   # σ_b = σ·e^Δ per row
                log_std = log_std + torch.as_tensor(offset, dtype=mean.dtype,
                                                    device=self.device)[:, None]
            if deterministic:
                u = mean
            else:
                noise = torch.randn(n, self.act_dim, generator=self._gen).to(self.device)
                u = mean + noise * torch.exp(log_std)
            a = torch.tanh(u)
            # log-prob of the action as it will be stored (same route as ρ in the update)
            u_st = torch.atanh(a.clamp(-_ATANH_LIMIT, _ATANH_LIMIT))
            logp = squashed_log_prob(u_st, mean, log_std)
        return a.cpu().numpy().astype(np.float32), logp.cpu().numpy().astype(np.float32)

    def _reward_ascent(self, obs_n: torch.Tensor, mean: torch.Tensor) -> torch.Tensor:
        """ĝ (N, A): the unit ascent direction of the reward critics' mean over members and
        atoms, ∇_u Q̄_R(s, tanh u) at u = mean, in the pre-tanh action space (0 where the
        gradient is 0)."""
        with torch.enable_grad():
            u = mean.detach().clone().requires_grad_(True)
            q = self.critics(obs_n, torch.tanh(u))[0].mean(dim=(0, 2))     # (N,)
            (g,) = torch.autograd.grad(q.sum(), u)
        return g / g.norm(dim=1, keepdim=True).clamp_min(1e-12)    # a zero g stays 0

    # --- storing ------------------------------------------------------------------------------
    def observe(self, stream_ids: Any, obs: Any, action: Any, mu_logp: Any, reward: Any,
                costs: Any, terminated: Any, truncated: Any, next_obs: Any) -> None:
        """Store one fleet step: row i is a transition of stream stream_ids[i].

        next_obs must be the true successor (the env's final_obs on an episode end).
        """
        ids = np.asarray(stream_ids).reshape(-1)
        if ids.size and not np.issubdtype(ids.dtype, np.integer):
            raise ValueError(f'stream_ids must be integers, got dtype {ids.dtype}')
        n = ids.shape[0]
        data = self._check_transitions(n, obs, action, mu_logp, reward, costs, terminated,
                                       truncated, next_obs)
        self.normalizer.update(data['obs'])
        self.replay.add(ids, **data)
        self.total_steps += n

    def add_segment(self, stream_id: int, arrays: dict[str, Any], continues: bool = True) -> None:
        """Store L consecutive transitions of one stream (e.g. a chunk from a remote actor).

        arrays: obs (L, D), action (L, A), mu_logp (L,), reward (L,), costs (L, K),
        terminated (L,), truncated (L,), next_obs (L, D).
        """
        expected = ('obs', 'action', 'mu_logp', 'reward', 'costs', 'terminated', 'truncated',
                    'next_obs')
        missing = [k for k in expected if k not in arrays]
        if missing:
            raise ValueError(f'add_segment: missing arrays {missing}')
        extra = [k for k in arrays if k not in expected]
        if extra:
            raise ValueError(f'add_segment: unknown arrays {extra}')
        n = int(np.asarray(arrays['reward']).reshape(-1).shape[0])
        data = self._check_transitions(n, *(arrays[k] for k in expected))
        self.normalizer.update(data['obs'])
        self.replay.add_segment(stream_id, data, continues=continues)
        self.total_steps += n

    def should_update(self) -> bool:
        """True when `update_every` steps passed since the last update, past the random start,
        and the replay holds a full segment."""
        cfg = self.cfg
        return (self.total_steps >= cfg.random_start_steps
                and self.total_steps - self.last_update_step >= cfg.update_every
                and self.replay.can_sample(cfg.segment_length))

    # --- update -------------------------------------------------------------------------------
    def _sync(self) -> None:
        if self.device.type == 'cuda':
            torch.cuda.synchronize(self.device)

    def _surrogate_values(self, atoms: torch.Tensor) -> torch.Tensor:
        """Q-form values X (S,): X_0 = mean Q_R (batch × critics × atoms), X_k = risk_α(Z_Ck)."""
        x_r = atoms[0].mean().reshape(1)
        if self.num_costs == 0:
            return x_r
        x_c = risk_measure(self.cfg.risk, atoms[1:], self.cfg.risk_level, start_dim=1)
        return torch.cat([x_r, x_c])

    def _v_surrogate_values(self, ratio: torch.Tensor, data_atoms: torch.Tensor,
                            old_atoms: torch.Tensor) -> torch.Tensor:
        """V-form values X (S,) (supplement eq. 15/16): E_{a~π'} by importance weighting.

        Per state n: moment m_n(a) = mean over critics × atoms of Z(s_n, a) (and of Z² for the
        costs' std); E_{a~π'}[m] ≈ V_n + ρ'_n (m_n(a_t) − V_n), V_n = m_n(a ~ π_old).
        """
        def moment(x_data: torch.Tensor, x_old: torch.Tensor) -> torch.Tensor:
            v = x_old.mean(dim=(0, 2))                         # baseline V_n, (N,)
            return (v + ratio * (x_data.mean(dim=(0, 2)) - v)).mean()
        out = [moment(data_atoms[0], old_atoms[0])]
        s_alpha = sigma_alpha(self.cfg.risk_level)
        for k in range(1, self.num_signals):
            m1 = moment(data_atoms[k], old_atoms[k])           # mean
            if s_alpha == 0.0:
                out.append(m1)
                continue
            m2 = moment(data_atoms[k].square(), old_atoms[k].square())   # second moment
            out.append(m1 + s_alpha * torch.sqrt((m2 - m1.square()).clamp_min(_VAR_FLOOR)))
        return torch.stack(out)

    def update(self, policy_step: bool = True) -> dict[str, float]:
        """One SDAC update; returns a dict of floats (losses, F_k, d_k, J, KL, step, timings).
        policy_step=False: TD(λ) targets and critic epochs only (critic warm-up)."""
        cfg = self.cfg
        if not self.replay.can_sample(cfg.segment_length):
            raise ValueError(f'update: the replay holds no stream with segment_length = '
                             f'{cfg.segment_length} steps yet')
        self._sync()
        t_start = time.perf_counter()
        stats: dict[str, float] = {}
        length = cfg.segment_length
        batch = self.replay.sample_segments(cfg.batch_size // length, length,
                                            cfg.latest_steps // length,
                                            generator=self._gen).to(self.device)
        n_seg = batch.reward.shape[0]
        n = n_seg * length
        flat = lambda x: x.reshape(n, *x.shape[2:])  # noqa: E731  (B, L, ...) → (N, ...)
        obs_n = self.normalizer.normalize(flat(batch.obs))
        next_obs_n = self.normalizer.normalize(flat(batch.next_obs))
        action = flat(batch.action)

        # (2) TD(λ) targets for all K + 1 signals -------------------------------------------
        with torch.no_grad():
            # ρ_t = π(a_t|s_t)/μ(a_t|s_t), clipped to [0, ρ_max]
            log_ratio = self.actor.log_prob(obs_n, action) - flat(batch.mu_logp)
            rho = torch.exp(log_ratio.clamp(max=math.log(cfg.rho_clip))).view(n_seg, length)
            # a' ~ π(s_{t+1}) and the target atoms of both critics
            noise = torch.randn(n, self.act_dim, generator=self._gen).to(self.device)
            a_next, _ = self.actor.sample(next_obs_n, noise)
            next_atoms = self.critics(next_obs_n, a_next)                 # (S, C, N, M)
            signals = torch.cat([batch.reward.unsqueeze(-1), batch.costs], dim=-1)   # (B, L, S)
            self._sync()
            t_fwd = time.perf_counter()
            if cfg.distributional:
                pooled = next_atoms.permute(2, 0, 1, 3).reshape(n_seg, length,
                                                                self.num_signals, -1)
                targets = td_lambda_targets(signals, pooled, rho, batch.terminated, batch.done,
                                            cfg.gamma, cfg.td_lambda, cfg.n_target_atoms)
                targets = targets.reshape(n, self.num_signals, -1).transpose(0, 1)  # (S, N, M')
            else:
                q_next = next_atoms.mean(dim=(1, 3)).t().reshape(n_seg, length, -1)
                targets = td_lambda_returns(signals, q_next, rho, batch.terminated, batch.done,
                                            cfg.gamma, cfg.td_lambda)
                targets = targets.reshape(n, self.num_signals).t()              # (S, N)
            targets = targets.contiguous()
            self._sync()
        t_td = time.perf_counter()
        stats['time/td_forward'] = t_fwd - t_start
        stats['time/td_targets'] = t_td - t_fwd
        stats['rho_mean'] = float(rho.mean())
        stats['target_mean/reward'] = float(targets[0].mean())
        for k in range(self.num_costs):
            stats[f'target_mean/cost{k}'] = float(targets[k + 1].mean())

        # (3) critic epochs ------------------------------------------------------------------
        losses = self._critic_epochs(obs_n, action, targets)
        self._sync()
        t_critic = time.perf_counter()
        stats['time/critic'] = t_critic - t_td
        names = ['reward'] + [f'cost{k}' for k in range(self.num_costs)]
        for i, name in enumerate(names):
            stats[f'critic_loss/{name}'] = float(losses[i]) if losses is not None else math.nan

        # (4) policy step; (5) entropy coefficient --------------------------------------------
        if not policy_step:       # warm-up: no policy step (kind 'none', flagged)
            stats.update(NO_STEP)
            stats['step/warmup'] = 1.0
        else:
            if cfg.policy_states > 0:
                # independent replay states: a low-variance F_k (see SDACConfig.policy_states)
                states = self.sample_policy_states(cfg.policy_states)
            else:
                live = (live_transitions(flat(batch.obs), flat(batch.next_obs))
                        if cfg.policy_frozen != 'act' else None)
                states = (obs_n, action, flat(batch.mu_logp), live)
                if self.policy_streams is not None:
                    # the segments of the policy's streams only (set_policy_streams)
                    keep = self.policy_streams[batch.stream.cpu()].repeat_interleave(length)
                    stats['policy_states/other_streams'] = float(1.0 - keep.float().mean())
                    keep = keep.to(self.device)
                    states = tuple(None if x is None else x[keep] for x in states)
            if states[0].shape[0] == 0:   # no segment of the policy's streams in the batch
                stats.update(NO_STEP)
            else:
                stats.update(self._policy_step_on(*states))
        self._sync()
        t_policy = time.perf_counter()
        stats['time/policy'] = t_policy - t_critic
        stats['time/total'] = t_policy - t_start
        stats['num_samples'] = float(n)
        self.num_updates += 1
        self.last_update_step = self.total_steps
        stats['num_updates'] = float(self.num_updates)
        stats['total_steps'] = float(self.total_steps)
        return stats

    def sample_policy_states(self, n: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor,
                                                    torch.Tensor | None]:
        """n independent replay transitions for the policy step, from the newest
        `policy_window` steps when set and from the `policy_streams` only: (normalised obs
        (n, obs_dim), action (n, A), log μ (n,), live mask (n,), or None when
        `policy_frozen` is 'act') on the agent's device."""
        window = self.cfg.policy_window
        newest = max(1, window // self.num_streams) if window else None
        mark = self.cfg.policy_frozen != 'act'
        keys = ('obs', 'action', 'mu_logp') + (('next_obs',) if mark else ())
        draw = self.replay.sample_transitions(n, keys=keys, generator=self._gen, newest=newest,
                                              streams=self.policy_streams)
        draw = {k: v.to(self.device) for k, v in draw.items()}
        live = live_transitions(draw['obs'], draw['next_obs']) if mark else None
        return self.normalizer.normalize(draw['obs']), draw['action'], draw['mu_logp'], live

    def _policy_step_on(self, obs_n: torch.Tensor, action: torch.Tensor, mu_logp: torch.Tensor,
                        live: torch.Tensor | None) -> dict[str, float]:
        """The policy step with `live` (None = every state live) as `policy_frozen` says:
        'drop' runs it on the live states only, 'fixed' on all states with the frozen ones
        held at π_old's action; no step when no state is live."""
        stats: dict[str, float] = {}
        frozen = None
        if live is not None:
            stats['policy_states/frozen'] = float(1.0 - live.float().mean())
            if not bool(live.any()):      # every state frozen: nothing the policy acts on
                stats.update(NO_STEP)
                return stats
            if not bool(live.all()):
                if self.cfg.policy_frozen == 'drop':
                    obs_n, action, mu_logp = obs_n[live], action[live], mu_logp[live]
                else:
                    frozen = ~live
        stats.update(self._policy_step(obs_n, action, mu_logp, frozen))
        return stats

    def _critic_epochs(self, obs_n: torch.Tensor, action: torch.Tensor,
                       targets: torch.Tensor) -> torch.Tensor | None:
        """Quantile regression (or MSE) of every critic on its signal's targets.

        targets: (S, N, M') sorted atoms (distributional) or (S, N) returns.
        Returns the per-signal loss of the last minibatch, (S,).
        """
        cfg = self.cfg
        n = obs_n.shape[0]
        last = None
        for _ in range(cfg.critic_epochs):
            if cfg.critic_minibatch is None or cfg.critic_minibatch >= n:
                chunks = [None]
            else:
                perm = torch.randperm(n, generator=self._gen).to(self.device)
                chunks = list(perm.split(cfg.critic_minibatch))
            for idx in chunks:
                o, a, y = ((obs_n, action, targets) if idx is None else
                           (obs_n[idx], action[idx], targets[:, idx]))
                pred = self.critics(o, a)                                 # (S, C, n, M)
                if cfg.distributional:
                    loss = quantile_regression_loss(pred, y, self.taus)   # (S,)
                else:
                    # MSE of each critic to the TD(λ) return, summed over critics
                    loss = (pred[..., 0] - y[:, None, :]).square().mean(-1).sum(-1)
                self.critic_opt.zero_grad(set_to_none=True)
                loss.sum().backward()
                self._clip_critic_grads()
                self.critic_opt.step()
                last = loss.detach()
        return last

    def _clip_critic_grads(self) -> torch.Tensor:
        """Clip each signal's ensemble gradient norm to cfg.grad_clip; returns the norms (S,)."""
        c = self.critics
        s, k = c.n_signals, c.n_critics
        sq = torch.zeros(s, device=self.device)
        views = []
        for p in c.parameters():
            if p.grad is None:
                continue
            if p is c.w_obs or p is c.w_act:
                g = p.grad.view(p.shape[0], s, k, -1).transpose(0, 1)  # (S, in, C, h)
            else:
                g = p.grad.view(s, k, *p.shape[1:])                   # (S, C, ...)
            sq += g.square().reshape(s, -1).sum(-1)
            views.append(g)
        norm = sq.sqrt()
        scale = (self.cfg.grad_clip / (norm + 1e-6)).clamp(max=1.0)
        for g in views:
            g.mul_(scale.view(s, *([1] * (g.dim() - 1))))
        return norm

    def policy_surrogates(self, obs_n: torch.Tensor, action: torch.Tensor,
                          mu_logp: torch.Tensor, noise: torch.Tensor,
                          frozen: torch.Tensor | None = None) -> PolicySurrogates:
        """The linearised policy problem at the current actor (critics must be frozen).

        Args:
            obs_n: (N, obs_dim) normalised batch states; action, mu_logp: (N, A), (N,) the
            stored behaviour actions and log μ (used by the 'v' surrogate); noise: (N, A) the
            ε fixed for this update.
            frozen: optional (N,) bool ('q' surrogate only): states where the policy cannot
            act. Their critics' atoms enter J and F_k at the action π_old takes there, held
            constant for every ψ, so they shift the values but add nothing to g, b_k, the
            entropy term or the KL.
        """
        cfg = self.cfg
        gamma, beta = cfg.gamma, self.beta
        actor, critics = self.actor, self.critics
        params = list(actor.parameters())
        n, s = obs_n.shape[0], self.num_signals
        if frozen is not None and cfg.surrogate != 'q':
            raise ValueError("policy_surrogates: frozen states need the 'q' surrogate")
        live = None if frozen is None else ~frozen
        with torch.no_grad():
            obs_feat = critics.obs_features(obs_n)                # state part of layer 1
            mean0, log_std0 = actor.dist_params(obs_n)            # π_old, pre-tanh
            if frozen is not None:     # π_old's action at the frozen states, held fixed
                a_frozen = torch.tanh(mean0 + noise * torch.exp(log_std0))[frozen]
                mean0_live, log_std0_live = mean0[live], log_std0.expand_as(mean0)[live]
            if cfg.surrogate == 'v':
                a_old = torch.tanh(mean0 + noise * torch.exp(log_std0))
                old_atoms = critics(None, a_old, obs_feat)        # Z(s, a ~ π_old): baselines
                data_atoms = critics(None, action, obs_feat)      # Z(s_t, a_t)

        def actor_terms() -> tuple[torch.Tensor, ...]:
            """(a, entropy estimate H, mean, log_std) at the current parameters."""
            mean, log_std = actor.dist_params(obs_n)
            u = mean + noise * torch.exp(log_std)                 # reparameterised pre-tanh
            if frozen is None:
                ent = -squashed_log_prob(u, mean, log_std).mean()
                return torch.tanh(u), ent, mean, log_std
            log_std = log_std.expand_as(mean)
            mean_l, log_std_l = mean[live], log_std[live]
            ent = -squashed_log_prob(u[live], mean_l, log_std_l).mean()
            a = torch.tanh(u).index_put((frozen,), a_frozen)      # frozen rows: constant
            return a, ent, mean_l, log_std_l

        def v_values() -> tuple[torch.Tensor, ...]:
            """V-form X (S,) at the current parameters, plus (mean, log_std)."""
            _, ent, mean, log_std = actor_terms()
            logp = actor.log_prob(obs_n, action)
            ratio = torch.exp((logp - mu_logp).clamp(max=math.log(cfg.rho_clip)))
            x = self._v_surrogate_values(ratio, data_atoms, old_atoms)
            return torch.cat([x[:1] + beta * ent, x[1:]]), mean, log_std

        # --- g = ∇J and b_k = ∇F_k: one backward for all K + 1 -------------------------------
        if cfg.surrogate == 'q':
            a, ent, _, _ = actor_terms()
            # per-signal action gradients: each signal's critics see their own copy of a
            a_rep = a.detach().unsqueeze(0).expand(s, n, self.act_dim).contiguous()
            a_rep.requires_grad_(True)
            x = self._surrogate_values(critics(None, a_rep, obs_feat))              # (S,)
            (grad_a,) = torch.autograd.grad(x.sum(), a_rep)                         # (S, N, A)
            # chain rule through the actor, one cotangent per signal (+ β∇H for J); a loop of
            # backward passes over the kept graph measured faster than is_grads_batched
            rows = []
            for i in range(s):
                outs, cots = [a], [grad_a[i]]
                if i == 0 and beta != 0.0:
                    outs.append(ent)
                    cots.append(torch.tensor(beta, dtype=ent.dtype, device=self.device))
                grad_i = torch.autograd.grad(outs, params, grad_outputs=cots,
                                             retain_graph=i < s - 1)
                rows.append(torch.cat([gr.reshape(-1) for gr in grad_i]))
            grads = [torch.stack(rows)]                                           # (S, P)
            x_now = torch.cat([x[:1].detach() + beta * ent.detach(), x[1:].detach()])
            x_old = x_now                                         # ψ = ψ_old here
        else:
            x, _, _ = v_values()
            eye = torch.eye(s, dtype=x.dtype, device=x.device)
            grads = torch.autograd.grad(x, params, grad_outputs=eye, is_grads_batched=True,
                                        allow_unused=True)
            grads = [gr if gr is not None else torch.zeros(s, *p.shape, device=self.device)
                     for gr, p in zip(grads, params)]
            x_now = x.detach()
            with torch.no_grad():                                 # X at π_old (Q form)
                x_old = self._surrogate_values(old_atoms)
                x_old[0] += beta * actor_terms()[1]
        jac = torch.cat([gr.reshape(s, -1) for gr in grads], dim=1)               # (S, P)
        # surrogates [X(ψ) − γ·X(ψ_old)]/(1 − γ): gradients ∇X/(1 − γ)
        g = jac[0] / (1.0 - gamma)                                                  # (P,)
        b_mat = jac[1:].t().contiguous() / (1.0 - gamma)                            # (P, K)
        j0 = float((x_now[0] - gamma * x_old[0]) / (1.0 - gamma))
        f0 = ((x_now[1:] - gamma * x_old[1:]) / (1.0 - gamma)).double().cpu().numpy()

        def evaluate(flat_params: torch.Tensor) -> tuple[float, np.ndarray, float]:
            """Real J, F_k (K,) and mean KL(π_old‖π) at the given flat parameters."""
            vector_to_parameters(flat_params, params)
            with torch.no_grad():
                if cfg.surrogate == 'q':
                    a, ent, mean, log_std = actor_terms()
                    x = self._surrogate_values(critics(None, a, obs_feat))
                    x = torch.cat([x[:1] + beta * ent, x[1:]])
                else:
                    x, mean, log_std = v_values()
                if frozen is None:
                    kl = gaussian_kl(mean0, log_std0, mean, log_std).mean()
                else:
                    kl = gaussian_kl(mean0_live, log_std0_live, mean, log_std).mean()
            j = (x[0] - gamma * x_old[0]) / (1.0 - gamma)
            f = (x[1:] - gamma * x_old[1:]) / (1.0 - gamma)
            return float(j), f.double().cpu().numpy(), float(kl)

        return PolicySurrogates(g=g.detach(), B=b_mat.detach(), J0=j0, F0=f0,
                                params0=parameters_to_vector(params).detach().clone(),
                                evaluate=evaluate)

    def _policy_step(self, obs_n: torch.Tensor, action: torch.Tensor,
                     mu_logp: torch.Tensor, frozen: torch.Tensor | None = None
                     ) -> dict[str, float]:
        """Trust-region step on the surrogates + line search; then the entropy coefficient.
        frozen: (N,) bool, states held at π_old's action (see `policy_surrogates`)."""
        cfg = self.cfg
        actor, critics = self.actor, self.critics
        params = list(actor.parameters())
        noise = torch.randn(obs_n.shape[0], self.act_dim,
                            generator=self._gen).to(self.device)   # ε fixed for the update
        d = np.asarray(cfg.d, dtype=np.float64)
        obs_live = obs_n if frozen is None else obs_n[~frozen]   # the Fisher's and H's states
        for p in critics.parameters():
            p.requires_grad_(False)
        times = [time.perf_counter()]
        try:
            sur = self.policy_surrogates(obs_n, action, mu_logp, noise, frozen)
            self._sync()
            times.append(time.perf_counter())
            hvp = tr.fisher_vector_product(actor, obs_live, cfg.cg_damping,
                                           subsample=cfg.fisher_subsample, generator=self._gen)
            step = tr.policy_direction(sur.g, sur.B, sur.F0, d, hvp, cfg.trust_region_eps,
                                       cfg.zeta, cfg.cg_iters,
                                       reach_fraction=cfg.reach_fraction)
            self._sync()
            times.append(time.perf_counter())
            check: dict[str, float] = {}
            accept = None if self.step_check is None else (
                lambda flat: self._step_check_accepts(sur.params0, flat, check))
            result = tr.line_search(sur.params0, step.direction.detach(), sur.evaluate, sur.J0,
                                    sur.F0, step.c, step.kind, cfg.trust_region_eps,
                                    cfg.line_search_decay, cfg.line_search_max_iters, d=d,
                                    accept=accept)
            vector_to_parameters(result.params, params)
            self._sync()
            times.append(time.perf_counter())
        finally:
            for p in critics.parameters():
                p.requires_grad_(True)
            for p in params:
                p.grad = None

        # (5) entropy coefficient
        with torch.no_grad():
            ent_noise = noise if frozen is None else noise[~frozen]
            mean, raw_log_std = actor.raw_dist_params(obs_live)
            log_std = raw_log_std.clamp(actor.log_std_min, actor.log_std_max)
            u = mean + ent_noise * torch.exp(log_std)
            entropy = float(-squashed_log_prob(u, mean, log_std).mean())
        if self.log_beta is not None:
            # SAC: minimise log β · (H − H_target)  → β grows when H < H_target
            loss = self.log_beta * (entropy - self.target_entropy)
            self.beta_opt.zero_grad(set_to_none=True)
            loss.backward()
            self.beta_opt.step()

        stats: dict[str, float] = {'J': sur.J0, 'J_new': float(result.J)}
        for k in range(self.num_costs):
            stats[f'F/{k}'] = float(sur.F0[k])
            stats[f'F_new/{k}'] = float(np.asarray(result.F)[k])
            stats[f'd/{k}'] = float(d[k])
            stats[f'c/{k}'] = float(np.asarray(step.c)[k])
        stats['kl'] = float(result.kl)
        for kind in STEP_KINDS:
            stats[f'step/{kind}'] = 1.0 if step.kind == kind else 0.0
        stats['line_search/accepted'] = 1.0 if result.accepted else 0.0
        stats['line_search/backtracks'] = float(result.n_backtracks)
        stats['line_search/step_fraction'] = float(result.step_fraction)
        if self.step_check is not None:
            stats['step_check/vetoed'] = 1.0 if result.vetoed else 0.0
            stats['step_check/falls_old'] = check.get('falls_old', math.nan)
            stats['step_check/falls_new'] = check.get('falls_new', math.nan)
        stats['entropy'] = entropy
        # σ pinned by the clamp (no gradient reaches it): 1 = σ is e^log_std_max everywhere
        stats['log_std/saturated'] = actor.log_std_saturation(raw_log_std)
        stats['log_std/mean'] = float(log_std.mean())
        stats['beta'] = self.beta
        stats['grad_norm/g'] = float(sur.g.norm())
        stats['time/policy_gradients'] = times[1] - times[0]
        stats['time/policy_direction'] = times[2] - times[1]
        stats['time/line_search'] = times[3] - times[2]
        return stats

    def _step_check_accepts(self, params0: torch.Tensor, flat: torch.Tensor,
                            out: dict[str, float]) -> bool:
        """The line search's last test (set_step_check): the stepped actor ψ may let no more
        simulated robots fall than ψ_old on the same rollout. Leaves the actor at ψ."""
        params = list(self.actor.parameters())
        vector_to_parameters(params0, params)
        falls_old = int(self.step_check(self))
        vector_to_parameters(flat, params)
        falls_new = int(self.step_check(self))
        out.update(falls_old=float(falls_old), falls_new=float(falls_new))
        return falls_new <= falls_old

    def set_step_check(self, check: Callable[[SDAC], int] | None) -> None:
        """A simulated test of every policy step, outside the paper's method (None: none).
        check(agent) runs the agent's actor as it now is and returns how many robots fell;
        the line search then takes its first step that passes the paper's tests only when
        check(ψ) ≤ check(ψ_old), and otherwise takes no step (stats step_check/*). The
        check must use the same commands and noise for both calls of one update. A run
        setting, not saved: the training loop sets it for TrainConfig.step_check_robots."""
        if check is not None and not callable(check):
            raise ValueError(f'step check must be callable or None, got {check!r}')
        self.step_check = check

    def set_policy_streams(self, streams) -> None:
        """Take the policy step's states (surrogates J and F_k, their gradients, Fisher
        products, line search) from these replay streams only: a sequence of stream ids, or
        None for every stream (the paper). The critics still learn on every stream. The
        training loop sets it for TrainConfig.explorer_states 'drop', so the states of robots
        that act with a wider noise than the policy's do not enter F_k."""
        if streams is None:
            self.policy_streams = None
            return
        ids = [int(i) for i in streams]
        p = self.replay.num_streams
        if not ids or any(not 0 <= i < p for i in ids) or len(set(ids)) != len(ids):
            raise ValueError(f'policy streams must be distinct stream ids in [0, {p}), at '
                             f'least one, got {ids!r}')
        mask = torch.zeros(p, dtype=torch.bool)
        mask[ids] = True
        self.policy_streams = mask

    def set_log_std_max(self, log_std_max: float) -> None:
        """Move the upper clamp of the actor's log σ (the training loop's
        `log_std_max_schedule`); the weights stay, so where the head's raw log σ lies above
        the new cap, σ = e^log_std_max in acting, in the policy step and in exports.
        `cfg.log_std_max` keeps the value the actor was built with."""
        value = float(log_std_max)
        if not (math.isfinite(value) and value > self.actor.log_std_min):
            raise ValueError(f'log_std_max must be finite and > log_std_min '
                             f'({self.actor.log_std_min}), got {log_std_max!r}')
        self.actor.log_std_max = value

    def load_policy(self, tensors: dict[str, torch.Tensor]) -> None:
        """Take the actor and the observation normaliser of a policy file (`export_policy`'s
        tensors, e.g. Policy.tensors()); critics, optimisers and replay are left as they are.
        The normaliser gets the file's mean and std with count = obs_norm_freeze_after (the
        file's statistics then stay fixed, as they were for a policy trained that long) or
        10⁶ samples when it never freezes."""
        actor = {k[len('actor.'):]: v for k, v in tensors.items() if k.startswith('actor.')}
        mine = self.actor.state_dict()
        shapes = {k: tuple(v.shape) for k, v in actor.items()}
        want = {k: tuple(v.shape) for k, v in mine.items()}
        if shapes != want:
            raise ValueError(f'init_policy: the policy\'s actor {shapes} does not match this '
                             f'agent\'s {want} (actor_hidden, obs and action sizes must agree)')
        self.actor.load_state_dict({k: v.to(mine[k].device, mine[k].dtype)
                                    for k, v in actor.items()})
        norm = self.normalizer
        mean = tensors['obs_norm.mean'].double().numpy()
        std = tensors['obs_norm.std'].double().numpy()
        count = norm.freeze_after if norm.freeze_after is not None else 1_000_000
        norm.mean = mean.copy()
        norm.m2 = np.maximum(std ** 2 - norm.eps, 0.0) * count      # var = m2 / count
        norm.count = int(count)

    # --- export -------------------------------------------------------------------------------
    def export_policy(self) -> dict[str, torch.Tensor]:
        """Inference tensors: actor weights ('actor.*'), normaliser ('obs_norm.*') and the
        log-std clamp ('policy.log_std_bounds'); all on CPU. See policy.Policy."""
        out = {f'actor.{k}': v.detach().cpu().clone() for k, v in self.actor.state_dict().items()}
        norm = self.normalizer
        out['obs_norm.mean'] = torch.as_tensor(norm.mean, dtype=torch.float32)
        out['obs_norm.std'] = torch.as_tensor(norm.std, dtype=torch.float32)
        out['obs_norm.clip'] = torch.tensor([norm.clip if norm.enabled else math.inf])
        out['obs_norm.enabled'] = torch.tensor([1 if norm.enabled else 0], dtype=torch.int64)
        out['policy.log_std_bounds'] = torch.tensor([self.actor.log_std_min,
                                                     self.actor.log_std_max])
        return out

    # --- checkpoints --------------------------------------------------------------------------
    def state(self, include_replay: bool = True) -> tuple[dict[str, torch.Tensor],
                                                          dict[str, Any]]:
        """Everything needed for an exact resume: (named tensors, JSON metadata)."""
        tensors: dict[str, torch.Tensor] = {}
        tensors.update({f'actor.{k}': v for k, v in self.actor.state_dict().items()})
        tensors.update({f'critics.{k}': v for k, v in self.critics.state_dict().items()})
        opt_t, opt_meta = ckpt.flatten_optimizer(self.critic_opt, 'optim.critic.')
        tensors.update(opt_t)
        meta_optim: dict[str, Any] = {'critic': opt_meta}
        if self.log_beta is not None:
            tensors['entropy.log_beta'] = self.log_beta.detach().reshape(1)
            beta_t, beta_meta = ckpt.flatten_optimizer(self.beta_opt, 'optim.beta.')
            tensors.update(beta_t)
            meta_optim['beta'] = beta_meta
        tensors.update(self.normalizer.state_tensors('obs_norm.'))
        if include_replay:
            tensors.update(self.replay.state_tensors('replay.'))
        tensors['rng.torch'] = self._gen.get_state()
        py_state = self._py_rng.getstate()
        meta = {
            'kind': 'sdac_agent',
            'dims': {'obs_dim': self.obs_dim, 'act_dim': self.act_dim,
                     'num_costs': self.num_costs, 'num_streams': self.num_streams},
            'config': self.cfg.to_dict(),
            'counters': {'total_steps': self.total_steps, 'num_updates': self.num_updates,
                         'last_update_step': self.last_update_step},
            'optim': meta_optim,
            'include_replay': bool(include_replay),
            'rng': {'numpy': self._np_rng.bit_generator.state,
                    'python': [py_state[0], list(py_state[1]), py_state[2]]},
        }
        return tensors, meta

    def save(self, path: str, include_replay: bool = True) -> None:
        """Write one safetensors checkpoint atomically (tmp file, fsync, os.replace)."""
        tensors, meta = self.state(include_replay)
        ckpt.save_file(path, tensors, meta)

    @classmethod
    def load(cls, path: str, device: str | torch.device | None = None) -> SDAC:
        """Rebuild an agent from `save` exactly (networks, optimisers, replay, RNG, counters)."""
        tensors, meta = ckpt.load_file(path)
        if meta.get('kind') != 'sdac_agent':
            raise ckpt.CheckpointError(f'{path}: not an SDAC agent checkpoint '
                                       f'(kind {meta.get("kind")!r})')
        try:
            cfg = SDACConfig.from_dict(meta['config'])
            dims = meta['dims']
        except (KeyError, ValueError) as exc:
            raise ckpt.CheckpointError(f'{path}: bad config in checkpoint ({exc})') from None
        agent = cls(dims['obs_dim'], dims['act_dim'], dims['num_costs'], cfg,
                    num_streams=dims['num_streams'], device=device)
        agent._load_state(tensors, meta, str(path))
        return agent

    def restore(self, path: str) -> None:
        """Load a checkpoint into this agent; its dims and architecture must match."""
        tensors, meta = ckpt.load_file(path)
        if meta.get('kind') != 'sdac_agent':
            raise ckpt.CheckpointError(f'{path}: not an SDAC agent checkpoint')
        dims = meta.get('dims', {})
        mine = {'obs_dim': self.obs_dim, 'act_dim': self.act_dim, 'num_costs': self.num_costs,
                'num_streams': self.num_streams}
        diff = {k: (dims.get(k), v) for k, v in mine.items() if dims.get(k) != v}
        cfg = meta.get('config', {})
        mine_cfg = self.cfg.to_dict()
        # a field the checkpoint's config lacks is older than the field: its default
        defaults = SDACConfig().to_dict()
        diff.update({k: (cfg.get(k, defaults[k]), mine_cfg[k]) for k in ARCHITECTURE_FIELDS
                     if cfg.get(k, defaults[k]) != mine_cfg[k]})
        if diff:
            detail = ', '.join(f'{k}: checkpoint {a!r} vs agent {b!r}' for k, (a, b) in
                               diff.items())
            raise ValueError(f'{path}: checkpoint does not match this agent ({detail})')
        self._load_state(tensors, meta, str(path))

    def _load_state(self, tensors: dict[str, torch.Tensor], meta: dict[str, Any],
                    origin: str) -> None:
        def load_module(module: torch.nn.Module, prefix: str) -> None:
            own = module.state_dict()
            for key, ref in own.items():
                name = prefix + key
                if name not in tensors:
                    raise ValueError(f'{origin}: checkpoint lacks tensor {name!r}')
                if tuple(tensors[name].shape) != tuple(ref.shape):
                    raise ValueError(f'{origin}: tensor {name!r} has shape '
                                     f'{tuple(tensors[name].shape)}, expected {tuple(ref.shape)}')
            module.load_state_dict({k: tensors[prefix + k] for k in own})

        try:
            load_module(self.actor, 'actor.')
            load_module(self.critics, 'critics.')
            ckpt.unflatten_optimizer(self.critic_opt, tensors, meta['optim']['critic'],
                                     'optim.critic.')
            # β is state only when adaptive. A checkpoint of a fixed-β run leaves an adaptive
            # agent's log β at log(entropy_coef) with a fresh Adam (a warm start that switches
            # to adaptive β); a fixed-β agent keeps its own entropy_coef (a warm start that
            # changes β), whatever the checkpoint's β was.
            if self.log_beta is not None and 'entropy.log_beta' in tensors:
                with torch.no_grad():
                    self.log_beta.copy_(tensors['entropy.log_beta'].reshape(()))
                ckpt.unflatten_optimizer(self.beta_opt, tensors, meta['optim']['beta'],
                                         'optim.beta.')
            self.normalizer.load_state_tensors(tensors, 'obs_norm.')
            if meta.get('include_replay', False):
                self.replay.load_state_tensors(tensors, 'replay.')
            self._gen.set_state(tensors['rng.torch'])
            self._np_rng.bit_generator.state = meta['rng']['numpy']
            version, state, gauss = meta['rng']['python']
            self._py_rng.setstate((version, tuple(state), gauss))
            counters = meta['counters']
            self.total_steps = int(counters['total_steps'])
            self.num_updates = int(counters['num_updates'])
            self.last_update_step = int(counters['last_update_step'])
        except KeyError as exc:
            raise ckpt.CheckpointError(f'{origin}: checkpoint lacks {exc}') from None
