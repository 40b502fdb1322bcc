"""Networks: the squashed-Gaussian actor and the batched ensemble of quantile critics.

Actor: MLP(s) → (μ, log σ) of a pre-tanh Gaussian; a = tanh(μ + ε·σ), ε ~ N(0, I), in
[−1, 1]^A (the action bounds). log π(a|s) = log N(u; μ, σ) − Σ log(1 − tanh²u), u = atanh a.

Critics: for each of S = K + 1 signals (reward, costs) an ensemble of C MLPs on [s, a] with
M outputs (quantile atoms at τ_i = (i + 0.5)/M; M = 1 for expected-value critics). All S·C
members are ONE module with stacked weights, so a forward pass is one matmul per layer
(torch.bmm over the E = S·C members) instead of S·C separate calls.
"""
from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as fn

__all__ = ['Actor', 'QuantileCritics', 'gaussian_kl', 'squashed_log_prob', 'quantile_taus',
           'quantile_regression_loss']

_LOG_2PI = math.log(2.0 * math.pi)
_ATANH_LIMIT = 1.0 - 1e-6   # stored actions are clamped inside (−1, 1) before atanh


def quantile_taus(m: int, dtype: torch.dtype = torch.float32,
                  device: torch.device | str | None = None) -> torch.Tensor:
    """Quantile levels of the critic atoms, τ_i = (i + 0.5)/M, shape (M,)."""
    return (torch.arange(m, dtype=dtype, device=device) + 0.5) / m


def squashed_log_prob(u: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """log π(tanh u) for u ~ N(mean, σ²), summed over action dims. Shapes (N, A) → (N,)."""
    z = (u - mean) * torch.exp(-log_std)
    # Gaussian log-density of u
    log_gauss = (-0.5 * z.square() - log_std - 0.5 * _LOG_2PI).sum(-1)
    # tanh correction, stable form: log(1 − tanh²u) = 2(log 2 − u − softplus(−2u))
    log_det = (2.0 * (math.log(2.0) - u - fn.softplus(-2.0 * u))).sum(-1)
    return log_gauss - log_det


def gaussian_kl(mean0: torch.Tensor, log_std0: torch.Tensor, mean1: torch.Tensor,
                log_std1: torch.Tensor) -> torch.Tensor:
    """KL(N0 ‖ N1) of diagonal Gaussians, summed over action dims: (N, A) → (N,).

    tanh is a bijection, so this is also the KL of the squashed (tanh-Gaussian) policies.
    """
    var0 = torch.exp(2.0 * log_std0)
    var1 = torch.exp(2.0 * log_std1)
    return (log_std1 - log_std0 + (var0 + (mean0 - mean1).square()) / (2.0 * var1) - 0.5).sum(-1)


class Actor(nn.Module):
    """Squashed-Gaussian policy π_ψ(a|s) on normalised observations."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...] = (512, 512),
                 log_std_min: float = -20.0, log_std_max: float = 2.0,
                 init_log_std: float = 0.0, head_gain: float = 0.01) -> None:
        super().__init__()
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.hidden = tuple(int(h) for h in hidden)
        self.log_std_min, self.log_std_max = float(log_std_min), float(log_std_max)
        layers: list[nn.Module] = []
        width = self.obs_dim
        for h in self.hidden:
            layers += [nn.Linear(width, h), nn.ReLU()]
            width = h
        self.trunk = nn.Sequential(*layers)
        self.head = nn.Linear(width, 2 * self.act_dim)        # → [μ, log σ]
        with torch.no_grad():
            # near-zero (head_gain 0.01) or zero (0) mean and a state-independent σ at the
            # start: head weights × head_gain, μ bias 0, log σ bias init_log_std
            self.head.weight.mul_(float(head_gain))
            self.head.bias.zero_()
            self.head.bias[self.act_dim:] = float(init_log_std)

    def raw_dist_params(self, obs_n: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The head's outputs (mean, log_std), each (N, A), log_std before its clamp."""
        out = self.head(self.trunk(obs_n))
        mean, log_std = out.split(self.act_dim, dim=-1)
        return mean, log_std

    def dist_params(self, obs_n: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Pre-tanh Gaussian (mean, log_std), each (N, A); log_std clamped."""
        mean, log_std = self.raw_dist_params(obs_n)
        return mean, log_std.clamp(self.log_std_min, self.log_std_max)

    def log_std_saturation(self, raw_log_std: torch.Tensor) -> float:
        """Fraction of raw log σ outputs (from `raw_dist_params`) at or beyond a clamp bound.

        Where the head's raw log σ lies outside [log_std_min, log_std_max] the clamp passes no
        gradient: no policy step (reward, cost or entropy term) can move σ there, so σ is a
        fixed hyperparameter (e^log_std_max when the head sits above the cap). 0 = σ is free.
        """
        out = (raw_log_std <= self.log_std_min) | (raw_log_std >= self.log_std_max)
        return float(out.float().mean())

    def sample(self, obs_n: torch.Tensor, noise: torch.Tensor | None = None,
               deterministic: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
        """a = tanh(μ + ε·σ) with the given ε (N, A); returns (a, log π(a|s)) (N, A), (N,)."""
        mean, log_std = self.dist_params(obs_n)
        if deterministic:
            u = mean
        else:
            if noise is None:
                noise = torch.randn_like(mean)
            u = mean + noise * torch.exp(log_std)            # reparameterised pre-tanh sample
        return torch.tanh(u), squashed_log_prob(u, mean, log_std)

    def log_prob(self, obs_n: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """log π(a|s) of given squashed actions a ∈ [−1, 1]^A: (N, A) → (N,)."""
        mean, log_std = self.dist_params(obs_n)
        u = torch.atanh(action.clamp(-_ATANH_LIMIT, _ATANH_LIMIT))
        return squashed_log_prob(u, mean, log_std)

    def entropy(self, obs_n: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        """Entropy estimate −log π(a|s) at the reparameterised sample, per state (N,)."""
        return -self.sample(obs_n, noise)[1]


class QuantileCritics(nn.Module):
    """S signals × C critics of Z(s, a) with n_out atoms each, as one batched MLP.

    Parameters (E = S·C members): `w_obs` (obs_dim, E·h₁) and `w_act` (act_dim, E·h₁) — the
    first layer split into its state and action parts, so the state part can be computed
    once and reused (policy step) — `b_in` (E, 1, h₁), then `w{i}`/`b{i}` (E, h_i, h_{i+1})
    and `w_out`/`b_out` (E, h_last, n_out). Each member is initialised like nn.Linear.
    """

    def __init__(self, obs_dim: int, act_dim: int, n_signals: int, n_critics: int,
                 n_out: int, hidden: tuple[int, ...] = (512, 512),
                 layer_norm: bool = False) -> None:
        super().__init__()
        self.layer_norm = bool(layer_norm)
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.n_signals, self.n_critics, self.n_out = int(n_signals), int(n_critics), int(n_out)
        self.hidden = tuple(int(h) for h in hidden)
        e, h0 = self.n_members, self.hidden[0]
        bound = 1.0 / math.sqrt(self.obs_dim + self.act_dim)
        self.w_obs = nn.Parameter(torch.empty(self.obs_dim, e * h0).uniform_(-bound, bound))
        self.w_act = nn.Parameter(torch.empty(self.act_dim, e * h0).uniform_(-bound, bound))
        self.b_in = nn.Parameter(torch.empty(e, 1, h0).uniform_(-bound, bound))
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        sizes = list(self.hidden) + [self.n_out]
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
            bound = 1.0 / math.sqrt(fan_in)
            w = torch.empty(e, fan_in, fan_out).uniform_(-bound, bound)
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(torch.empty(e, 1, fan_out).uniform_(-bound, bound)))

    @property
    def n_members(self) -> int:
        return self.n_signals * self.n_critics

    def obs_features(self, obs_n: torch.Tensor) -> torch.Tensor:
        """State part of the first layer plus its bias, every member: (N, obs_dim) → (N, E·h₁)."""
        return torch.addmm(self.b_in.view(-1), obs_n, self.w_obs)

    def forward(self, obs_n: torch.Tensor | None, act: torch.Tensor,
                obs_feat: torch.Tensor | None = None) -> torch.Tensor:
        """Atoms of every member.

        Args:
            obs_n: (N, obs_dim) normalised states (or None when `obs_feat` is given).
            act: (N, A) actions shared by all members, or (S, N, A) one action set per signal.
            obs_feat: optional precomputed `obs_features(obs_n)` (N, E·h₁).
        Returns:
            (S, C, N, n_out) atoms.
        """
        x = self.hidden_layers(obs_n, act, obs_feat)[-1]
        w, b = self.weights[-1], self.biases[-1]
        return torch.baddbmm(b, x, w).view(self.n_signals, self.n_critics, -1, self.n_out)

    def hidden_layers(self, obs_n: torch.Tensor | None, act: torch.Tensor,
                      obs_feat: torch.Tensor | None = None) -> list[torch.Tensor]:
        """Every hidden layer's activations, each (E, N, h_i), member e = signal·C + critic
        (arguments as in forward)."""
        s, e = self.n_signals, self.n_members
        if obs_feat is None:
            obs_feat = self.obs_features(obs_n)
        n = obs_feat.shape[0]
        if act.dim() == 2:
            # shared action: one matmul for all members, added onto the state part
            pre = torch.addmm(obs_feat, act, self.w_act)                     # (N, E·h₁)
        else:
            # one action set per signal: bmm over signals           (S, N, C·h₁) → (N, E·h₁)
            w = self.w_act.view(self.act_dim, s, -1).transpose(0, 1)        # (S, A, C·h₁)
            pre = obs_feat + torch.bmm(act, w).transpose(0, 1).reshape(n, -1)
        x = self._activate(pre.view(n, e, -1)).transpose(0, 1)             # (E, N, h₁)
        layers = [x]
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            layers.append(self._activate(torch.baddbmm(b, layers[-1], w)))   # act(x W + b)
        return layers

    def _activate(self, x: torch.Tensor) -> torch.Tensor:
        """ReLU of a hidden layer's pre-activations (…, h), layer-normalised over the h units
        first when `layer_norm` (SDACConfig.critic_layer_norm)."""
        if self.layer_norm:
            x = torch.nn.functional.layer_norm(x, x.shape[-1:])
        return torch.relu(x)


def quantile_regression_loss(pred: torch.Tensor, target: torch.Tensor,
                             taus: torch.Tensor) -> torch.Tensor:
    """Pinball (quantile-regression) loss of predicted atoms against sorted target atoms.

    loss = Σ_i mean_j ρ_{τ_i}(y_j − θ_i), ρ_τ(u) = u·(τ − 1[u < 0]), averaged over samples.
    Computed in O(M log M') per sample: with k_i = #{j: y_j < θ_i} and prefix sums of the
    sorted targets, Σ_j ρ_{τ_i}(y_j − θ_i) = τ_i(Σy − M'θ_i) − (Σ_{j<k_i} y_j − k_iθ_i).

    Args:
        pred: (S, C, N, M) predicted atoms.
        target: (S, N, M') target atoms, sorted ascending along the last dim.
        taus: (M,) quantile levels of the predicted atoms.
    Returns:
        (S,) loss per signal (summed over the C critics).
    """
    s, c, n, m = pred.shape
    m2 = target.shape[-1]
    theta = pred.permute(0, 2, 1, 3).reshape(s, n, c * m)                  # (S, N, C·M)
    target = target.detach().contiguous()
    k = torch.searchsorted(target, theta.detach().contiguous())            # #{y_j < θ_i}
    prefix = torch.nn.functional.pad(torch.cumsum(target, -1), (1, 0))     # (S, N, M' + 1)
    below = torch.gather(prefix, -1, k)                                    # Σ_{j<k} y_j
    tau = taus.repeat(c)                                                   # (C·M,)
    total = prefix[..., -1:]                                               # Σ_j y_j
    kf = k.to(theta.dtype)
    loss = tau * (total - m2 * theta) - (below - kf * theta)               # (S, N, C·M)
    return loss.sum(-1).mean(-1) / m2
