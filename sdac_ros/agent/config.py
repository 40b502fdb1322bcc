"""`SDACConfig`: every SDAC hyperparameter, at the paper's defaults (supplement Table 4).

Values follow `docs/method.md` (supplement Table 4 + the public implementation's defaults).
Cost limits are given as per-step *rates*; the thresholds of the constrained problem are
d_k = limit_k / (1 − γ) (discounted cost sums), and the slack ζ defaults to min_k d_k.
"""
from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ['SDACConfig', 'PRESETS', 'ARCHITECTURE_FIELDS']

#: fields that fix tensor shapes: a checkpoint can only be restored into a matching config
#: (the number of cost signals is checked with the dims; the limits' values are a setting a
#: warm start may change, e.g. a tighter training limit than the task's)
ARCHITECTURE_FIELDS = ('actor_hidden', 'critic_hidden', 'n_critics', 'n_atoms', 'distributional',
                       'replay_size', 'critic_layer_norm')


@dataclass
class SDACConfig:
    """Hyperparameters of SDAC. Defaults = the paper's locomotion settings."""

    # --- discounting, targets -------------------------------------------------------------
    gamma: float = 0.99
    """Discount factor γ."""
    td_lambda: float = 0.97
    """Trace decay λ of the TD(λ) target distribution (Algorithm 1), in [0, 1]."""
    rho_clip: float = 100.0
    """Upper clip of the importance ratio ρ_t = π(a_t|s_t)/μ(a_t|s_t) in the targets."""

    # --- critics --------------------------------------------------------------------------
    distributional: bool = True
    """True: quantile critics (SDAC). False: expected-value critics, MSE to the TD(λ) return
    (the SDAC-Q / OffTRC ablations of supplement C.2)."""
    n_atoms: int = 25
    """M: quantile atoms per critic, at τ_i = (i + 0.5)/M."""
    n_target_atoms: int = 50
    """M': atoms of the TD(λ) target distribution (= n_critics × M: both critics pooled)."""
    n_critics: int = 2
    """Critics per signal (ensemble; their atoms are pooled in the targets)."""
    critic_hidden: tuple[int, ...] = (512, 512)
    """Hidden layer widths of every critic MLP (ReLU)."""
    critic_layer_norm: bool = False
    """Normalise every critic hidden layer's pre-activations over its units (layer norm
    without gain or bias, per member and state: h = ReLU((x − mean x)/std x)) before the
    ReLU. False = the paper's plain ReLU MLP. Why (session 38): the cost critics' targets
    are ≈ 0 on most of a walking policy's states, and their second ReLU layer dies there: on
    a Cassie checkpoint the tilt and CoM critics had a median 0-2 % of their 512 second-layer
    units live on the policy's own states, and on 35-57 % of those states none at all, so
    Z(s, a) is a constant of a and ∂F_k/∂a = 0. With the norm about half of a layer's units
    are live at every state."""
    critic_lr: float = 3e-4
    """Adam learning rate of the critics."""
    critic_epochs: int = 20
    """Critic passes over the batch per update."""
    critic_minibatch: int | None = None
    """Minibatch size of a critic epoch; None = one full-batch gradient step per epoch."""
    grad_clip: float = 1.0
    """Gradient-norm clip of each signal's critic ensemble."""

    # --- actor / policy step --------------------------------------------------------------
    actor_hidden: tuple[int, ...] = (512, 512)
    """Hidden layer widths of the actor MLP (ReLU)."""
    log_std_min: float = -20.0
    """Lower clamp of the actor's pre-tanh log standard deviation."""
    log_std_max: float = 2.0
    """Upper clamp of the actor's pre-tanh log standard deviation."""
    init_log_std: float = 0.0
    """Bias of the log-std head at initialisation (σ = e^init_log_std before tanh)."""
    actor_head_gain: float = 0.01
    """Factor on the initial weights of the policy head (μ and log σ outputs). 0.01 gives a
    near-zero mean; 0 gives μ ≡ 0 at the start, so that with `random_start_steps: 0` the
    first episodes run the reference pose exactly (plus the σ noise): the recipes of the
    fragile robots (config/train_cassie.yaml) use it so that the cost critics' first data
    are not falls."""
    trust_region_eps: float = 0.001
    """Trust-region size ε: ½ xᵀHx ≤ ε (KL)."""
    reach_fraction: float = 1.0
    """ρ in (0, 1]: cap of the trust-region problem's constraint offsets,
    c_k = min(ρ·√(2ε b_kᵀH⁻¹b_k), F_k − d_k). 1 is the paper (supplement A.6): a constraint
    violated by more than one step can mend is made tangent to the region, the feasible set
    shrinks to one point and the step is a gradient-integration (recovery) step, which ignores
    J. With ρ < 1 such a constraint asks for ρ of the largest first-order decrease the region
    allows, so the step still lowers F_k at every update and spends the rest of the region on
    J. Gradient integration (infeasible problems) keeps the paper's cap."""
    cg_iters: int = 10
    """Conjugate-gradient iterations for H⁻¹v."""
    cg_damping: float = 0.01
    """Damping added to the Fisher-vector product."""
    fisher_subsample: float = 1.0
    """Fraction of the batch's states used for Fisher-vector products (1.0 = public code:
    whole batch); g and b_k always use the whole batch. The fast preset uses 0.1, which is
    7-9x cheaper but makes the step direction H⁻¹(…) noisy: on a Laikago checkpoint the
    mean pairwise cosine of the directions from independent draws was 0.24 at 0.1 and 0.85
    at 1.0 (session 8), with no change in the training course in two A/B runs."""
    policy_states: int = 0
    """States for the policy step (surrogates J and F_k, their gradients, Fisher products and
    the line search), drawn independently and uniformly from the whole replay with their
    stored actions and log μ; 0 = the update's segment batch (the public code). The mixture
    risk mean + σ_α·std over a segment batch jumps when the batch happens to hold a segment
    of a fallen robot (at α = 0.5 one such segment of 40 moves F_k by about d_k), so the step
    kind depends on the draw; independent states average over every episode in the replay.
    The critics still learn on the segment batch (TD(λ) needs contiguous segments)."""
    policy_window: int = 0
    """With policy_states > 0: draw them from the newest `policy_window` steps of the replay
    only (split evenly across the streams, like replay_size); 0 = the whole replay. F_k then
    measures the recent policies' states: a whole-replay F stays above d for as long as the
    replay remembers old falls (100 k steps ≈ 100 updates), and recovery steps go on that long
    in one direction, far past where the critics' data reach (session 8)."""
    policy_frozen: str = 'act'
    """How the policy step treats frozen transitions, those whose next observation equals
    their observation bit for bit. In the locomotion task a fallen robot is frozen to its
    episode's end (no early termination) and the step at its fall repeats, while every live
    observation differs from the next (the gait clock moves); the policy cannot act there.
    - 'act' (the public code): like every other state.
    - 'drop': left out of the policy step (surrogates, gradients, Fisher, line search).
      F_k then measures the live states' risk, which the policy can change.
    - 'fixed': kept in J's and F_k's values at the action π_old takes there, held constant
      (so F_k still counts the replay's falls, as with 'act'), but no gradient, Fisher or
      KL term comes from them.
    Why (session 12): a frozen state's cost atoms sit near 1/(1 − γ), so 6-7 % of them put a
    Cassie checkpoint's F_tilt at 25-30 against 0.3-1.2 over its live states (d = 2.5), and
    their spurious action slopes (the true ∂Q/∂a is 0 there), weighted up by the pooled std,
    turned b_tilt to cosine −0.5 against the live states' own. The critics learn on every
    transition either way, so a fall's cost reaches the pre-fall states through TD(λ)."""
    line_search_decay: float = 0.8
    """Backtracking factor of the line search."""
    line_search_max_iters: int = 10
    """Iteration cap of the line search (then no step is taken)."""
    surrogate: str = 'q'
    """'q': Q-function surrogates (supplement eq. 17, SDAC). 'v': importance-weighted
    advantage surrogates (eq. 15/16, the OffTRC-style ablation; mean_std risk only)."""

    # --- constraints ----------------------------------------------------------------------
    cost_limits: tuple[float, ...] = (0.025, 0.025, 0.4)
    """Per-step cost-rate limits, one per cost; d_k = limit_k/(1 − γ)."""
    risk_level: float = 1.0
    """Risk level α ∈ (0, 1] of every constraint (1 = risk neutral)."""
    risk: str = 'mean_std'
    """Risk measure: 'mean_std' (mean + σ_α·std, public code) or 'cvar' (exact CVaR_α)."""
    slack: float | None = None
    """ζ of gradient integration (discounted units); None = min_k d_k."""

    # --- entropy --------------------------------------------------------------------------
    entropy: str = 'fixed'
    """'fixed' β or 'adaptive' (SAC-style, towards target_entropy)."""
    entropy_coef: float = 0.001
    """β: the entropy coefficient (initial value when adaptive)."""
    target_entropy: float | None = None
    """Target entropy of the adaptive β; None = −dim(A)."""
    entropy_lr: float = 0.01
    """Adam learning rate of log β (adaptive only)."""

    # --- data -----------------------------------------------------------------------------
    replay_size: int = 100_000
    """Replay capacity in transitions (split evenly across the streams)."""
    batch_size: int = 10_000
    """Transitions per update = latest_steps + random contiguous segments."""
    latest_steps: int = 1_000
    """The most recent transitions always in the batch (taken per stream)."""
    segment_length: int = 100
    """L: length of each contiguous replay segment (the TD(λ) recursion runs over it)."""
    update_every: int = 1_000
    """Environment steps (summed over streams) between updates."""
    random_start_steps: int = 10_000
    """Steps of uniform random actions before the actor acts and updates begin."""
    obs_normalize: bool = True
    """Normalise observations with running mean/std."""
    obs_clip: float = 10.0
    """Clip of normalised observations."""
    obs_norm_freeze_after: int | None = 1_000_000
    """Stop updating the normaliser after this many samples (None = never)."""
    obs_norm_min_std: float = 0.0
    """Floor on the normaliser's per-feature std, in the features' own units (rad, rad/s,
    m/s; 0 = none, as in the public code). Features that barely vary under small exploration
    noise (Cassie's hip roll angle: 0.006 rad) are otherwise scaled up ~100×, and a deviation
    of a few degrees clips the network's input at ±obs_clip. legged_gym's normaliser adds
    0.01 to the std for the same reason."""

    # --- runtime --------------------------------------------------------------------------
    device: str = 'auto'
    """'auto' (cuda if available), 'cpu' or 'cuda'."""
    torch_threads: int | None = None
    """torch.set_num_threads at agent creation (None = leave as is)."""
    seed: int = 0
    """Seed of networks, sampling and replay."""

    # ---------------------------------------------------------------------------------------
    def __post_init__(self) -> None:
        self.critic_hidden = tuple(int(h) for h in self.critic_hidden)
        self.actor_hidden = tuple(int(h) for h in self.actor_hidden)
        self.cost_limits = tuple(float(c) for c in self.cost_limits)
        self.validate()

    @property
    def d(self) -> tuple[float, ...]:
        """Thresholds d_k = limit_k/(1 − γ) (discounted cost sums)."""
        return tuple(c / (1.0 - self.gamma) for c in self.cost_limits)

    @property
    def zeta(self) -> float:
        """Slack ζ of gradient integration (discounted units): `slack` or min_k d_k."""
        if self.slack is not None:
            return float(self.slack)
        return min(self.d) if self.d else 0.0

    def validate(self) -> None:
        """Raise ValueError naming the first field that is out of range."""
        def need(ok: bool, msg: str) -> None:
            if not ok:
                raise ValueError(f'SDACConfig: {msg}')

        need(0.0 < self.gamma < 1.0, f'gamma must be in (0, 1), got {self.gamma}')
        need(0.0 <= self.td_lambda <= 1.0, f'td_lambda must be in [0, 1], got {self.td_lambda}')
        need(self.rho_clip > 0, f'rho_clip must be > 0, got {self.rho_clip}')
        need(self.trust_region_eps > 0,
             f'trust_region_eps (ε) must be > 0, got {self.trust_region_eps}')
        need(0.0 < self.risk_level <= 1.0,
             f'risk_level (α) must be in (0, 1], got {self.risk_level}')
        need(self.risk in ('mean_std', 'cvar'),
             f"risk must be 'mean_std' or 'cvar', got {self.risk!r}")
        need(self.entropy in ('fixed', 'adaptive'),
             f"entropy must be 'fixed' or 'adaptive', got {self.entropy!r}")
        need(self.surrogate in ('q', 'v'), f"surrogate must be 'q' or 'v', got {self.surrogate!r}")
        need(self.policy_frozen in ('act', 'drop', 'fixed'),
             f"policy_frozen must be 'act', 'drop' or 'fixed', got {self.policy_frozen!r}")
        need(not (self.surrogate == 'v' and self.policy_frozen == 'fixed'),
             "policy_frozen 'fixed' needs surrogate 'q'")
        need(not (self.surrogate == 'v' and self.risk == 'cvar'),
             "surrogate 'v' supports risk 'mean_std' only")
        need(self.device in ('auto', 'cpu', 'cuda') or self.device.startswith('cuda:'),
             f"device must be 'auto', 'cpu' or 'cuda', got {self.device!r}")
        need(self.n_atoms >= 1, f'n_atoms must be >= 1, got {self.n_atoms}')
        need(self.n_target_atoms >= 1, f'n_target_atoms must be >= 1, got {self.n_target_atoms}')
        need(self.n_critics >= 1, f'n_critics must be >= 1, got {self.n_critics}')
        need(len(self.critic_hidden) >= 1 and min(self.critic_hidden) >= 1,
             f'critic_hidden must be non-empty positive widths, got {self.critic_hidden}')
        need(len(self.actor_hidden) >= 1 and min(self.actor_hidden) >= 1,
             f'actor_hidden must be non-empty positive widths, got {self.actor_hidden}')
        need(self.critic_lr > 0, f'critic_lr must be > 0, got {self.critic_lr}')
        need(self.critic_epochs >= 0, f'critic_epochs must be >= 0, got {self.critic_epochs}')
        need(self.critic_minibatch is None or self.critic_minibatch >= 1,
             f'critic_minibatch must be None or >= 1, got {self.critic_minibatch}')
        need(self.grad_clip > 0, f'grad_clip must be > 0, got {self.grad_clip}')
        need(self.log_std_min < self.log_std_max,
             f'log_std_min ({self.log_std_min}) must be < log_std_max ({self.log_std_max})')
        need(self.actor_head_gain >= 0,
             f'actor_head_gain must be >= 0, got {self.actor_head_gain}')
        need(self.log_std_min <= self.init_log_std <= self.log_std_max,
             f'init_log_std must lie in [log_std_min, log_std_max], got {self.init_log_std}')
        need(self.cg_iters >= 1, f'cg_iters must be >= 1, got {self.cg_iters}')
        need(0.0 < self.reach_fraction <= 1.0,
             f'reach_fraction (ρ) must be in (0, 1], got {self.reach_fraction}')
        need(self.cg_damping >= 0, f'cg_damping must be >= 0, got {self.cg_damping}')
        need(self.policy_states >= 0, f'policy_states must be >= 0, got {self.policy_states}')
        need(self.policy_window >= 0, f'policy_window must be >= 0, got {self.policy_window}')
        need(0.0 < self.fisher_subsample <= 1.0,
             f'fisher_subsample must be in (0, 1], got {self.fisher_subsample}')
        need(0.0 < self.line_search_decay < 1.0,
             f'line_search_decay must be in (0, 1), got {self.line_search_decay}')
        need(self.line_search_max_iters >= 1,
             f'line_search_max_iters must be >= 1, got {self.line_search_max_iters}')
        need(all(math.isfinite(c) and c >= 0 for c in self.cost_limits),
             f'cost_limits must be finite and >= 0, got {self.cost_limits}')
        need(self.slack is None or self.slack >= 0, f'slack must be >= 0, got {self.slack}')
        need(self.entropy_coef >= 0, f'entropy_coef (β) must be >= 0, got {self.entropy_coef}')
        need(not (self.entropy == 'adaptive' and self.entropy_coef <= 0),
             'adaptive entropy needs entropy_coef > 0 (it adapts log β)')
        need(self.entropy_lr > 0, f'entropy_lr must be > 0, got {self.entropy_lr}')
        need(self.replay_size >= 1, f'replay_size must be >= 1, got {self.replay_size}')
        need(self.segment_length >= 1, f'segment_length must be >= 1, got {self.segment_length}')
        need(self.batch_size >= self.segment_length,
             f'batch_size ({self.batch_size}) must be >= segment_length ({self.segment_length})')
        need(self.batch_size % self.segment_length == 0,
             f'batch_size ({self.batch_size}) must be a multiple of segment_length '
             f'({self.segment_length})')
        need(0 <= self.latest_steps <= self.batch_size,
             f'latest_steps must be in [0, batch_size], got {self.latest_steps}')
        need(self.latest_steps % self.segment_length == 0,
             f'latest_steps ({self.latest_steps}) must be a multiple of segment_length '
             f'({self.segment_length})')
        need(self.update_every >= 1, f'update_every must be >= 1, got {self.update_every}')
        need(self.random_start_steps >= 0,
             f'random_start_steps must be >= 0, got {self.random_start_steps}')
        need(self.obs_clip > 0, f'obs_clip must be > 0, got {self.obs_clip}')
        need(math.isfinite(self.obs_norm_min_std) and self.obs_norm_min_std >= 0.0,
             f'obs_norm_min_std must be finite and >= 0, got {self.obs_norm_min_std}')
        need(self.obs_norm_freeze_after is None or self.obs_norm_freeze_after >= 1,
             f'obs_norm_freeze_after must be None or >= 1, got {self.obs_norm_freeze_after}')
        need(self.torch_threads is None or self.torch_threads >= 1,
             f'torch_threads must be None or >= 1, got {self.torch_threads}')

    # --- (de)serialisation ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain dict (tuples as lists): YAML/JSON friendly."""
        out = dataclasses.asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, values: dict[str, Any], base: SDACConfig | None = None) -> SDACConfig:
        """Build a config from `values` on top of `base` (default: the paper's defaults).

        Unknown key → KeyError naming it; a value of the wrong type or out of range →
        ValueError naming the field.
        """
        if not isinstance(values, dict):
            raise ValueError(f'SDACConfig.from_dict needs a dict, got {type(values).__name__}')
        hints = typing.get_type_hints(cls)
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(values) - set(names))
        if unknown:
            raise KeyError(f'SDACConfig: unknown key(s) {unknown}; known: {names}')
        merged = (base if base is not None else cls()).to_dict()
        for key, value in values.items():
            merged[key] = _coerce(key, value, hints[key])
        return cls(**merged)

    @classmethod
    def from_json(cls, text: str) -> SDACConfig:
        return cls.from_dict(json.loads(text))

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> SDACConfig:
        """A named preset ('paper' or 'fast'), optionally with field overrides."""
        if name not in PRESETS:
            raise KeyError(f'unknown SDAC preset {name!r}; known: {sorted(PRESETS)}')
        return cls.from_dict({**PRESETS[name], **overrides})

    @classmethod
    def from_yaml(cls, path: str | Path, preset: str = 'paper') -> SDACConfig:
        """Read preset `preset` from a YAML file.

        Layout: a mapping of preset names to field mappings, optionally under a top-level
        `presets:` key. A preset may name `inherit: <preset>` (another preset of the file or a
        built-in one); a preset that shares a built-in's name starts from that built-in.
        """
        import yaml

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f'SDAC config file not found: {path}')
        with open(path, encoding='utf-8') as fh:
            doc = yaml.safe_load(fh) or {}
        if not isinstance(doc, dict):
            raise ValueError(f'{path}: expected a mapping of presets, got {type(doc).__name__}')
        if 'presets' in doc and isinstance(doc['presets'], dict):
            doc = doc['presets']

        def build(name: str, seen: tuple[str, ...]) -> SDACConfig:
            if name in seen:
                raise ValueError(f'{path}: preset inheritance cycle {seen + (name,)}')
            if name not in doc:
                if name in PRESETS:
                    return cls.preset(name)
                raise KeyError(f'{path}: no preset {name!r}; file has {sorted(doc)}, '
                               f'built-in {sorted(PRESETS)}')
            entry = dict(doc[name] or {})
            if not isinstance(entry, dict):
                raise ValueError(f'{path}: preset {name!r} must be a mapping')
            parent = entry.pop('inherit', None)
            if parent is not None:
                base = build(str(parent), seen + (name,))
            elif name in PRESETS:
                base = cls.preset(name)
            else:
                base = cls()
            try:
                return cls.from_dict(entry, base=base)
            except (KeyError, ValueError) as exc:
                raise type(exc)(f'{path}, preset {name!r}: {exc}') from None

        return build(preset, ())


def _coerce(key: str, value: Any, hint: Any) -> Any:
    """Convert a YAML/JSON value to the field's declared type; ValueError if impossible."""
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    optional = origin in (typing.Union, types.UnionType) and type(None) in args
    if optional:
        if value is None:
            return None
        inner = [a for a in args if a is not type(None)]
        hint = inner[0]
        origin = typing.get_origin(hint)
        args = typing.get_args(hint)
    try:
        if origin is tuple:
            if isinstance(value, (str, bytes)) or not hasattr(value, '__iter__'):
                raise TypeError
            elem = args[0] if args else float
            return tuple(_scalar(v, elem) for v in value)
        return _scalar(value, hint)
    except (TypeError, ValueError):
        raise ValueError(f'SDACConfig: field {key!r} expects {hint}, got {value!r}') from None


def _scalar(value: Any, hint: Any) -> Any:
    if hint is bool:
        if not isinstance(value, bool):
            raise TypeError
        return value
    if hint is int:
        if isinstance(value, bool) or not float(value).is_integer():
            raise TypeError
        return int(value)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise TypeError
        return value
    return value


#: named presets: field overrides on top of the paper's defaults
PRESETS: dict[str, dict[str, Any]] = {
    # the paper's settings (supplement Table 4, locomotion, public-code defaults)
    'paper': {},
    # same method, less arithmetic per update: narrower networks, fewer critic epochs,
    # a smaller batch (the critic epochs dominate the update time on CPUs)
    'fast': {
        'actor_hidden': (256, 256),
        'critic_hidden': (256, 256),
        'critic_epochs': 5,
        'batch_size': 4_000,
        'latest_steps': 1_000,
        'segment_length': 100,
        'fisher_subsample': 0.1,
    },
}
