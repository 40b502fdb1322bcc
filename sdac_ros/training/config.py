"""`TrainConfig`: everything a training run needs besides the SDAC hyperparameters
(which live in `sdac_ros.agent.SDACConfig`, selected by `preset` plus `sdac` overrides)."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

__all__ = ['TrainConfig', 'log_std_cap', 'EVAL_SEED', 'CONFIRM_SEED']

#: seed of the periodic evaluation (the seed `sdac-eval` uses by default)
EVAL_SEED = 12345
#: default held-out seed a best-policy candidate must also pass (`confirm_seeds`)
CONFIRM_SEED = 12346


@dataclass
class TrainConfig:
    """One training run. Every field can be set from YAML (`config/train.yaml`)."""

    robot: str = 'mini_cheetah'
    """Robot name (a file in config/robots/) or a path to a robot YAML file."""
    preset: str = 'fast'
    """SDAC hyperparameter preset: 'fast' (this machine) or 'paper' (supplement Table 4)."""
    sdac: dict[str, Any] = field(default_factory=dict)
    """Overrides of single SDACConfig fields on top of the preset, e.g. {'critic_epochs': 5}."""
    task: dict[str, Any] = field(default_factory=dict)
    """Overrides of TaskConfig fields, e.g. {'trajectory_generator': False}."""
    num_envs: int = 16
    """Robots simulated in lockstep in-process (one MuJoCo fleet)."""
    num_threads: int = 2
    """Native threads for batched MuJoCo stepping and torch (both cores here)."""
    total_steps: int = 2_000_000
    """Environment steps (summed over the fleet) to train for."""
    run_dir: str = 'runs/mini_cheetah'
    """Folder for checkpoint.safetensors, progress.csv, eval.csv and policy exports."""
    seed: int = 0
    """Seed of the agent, the environment episodes and the evaluation."""
    device: str = 'auto'
    """'auto' (CUDA when present), 'cpu' or 'cuda'."""
    eval_every: int = 100_000
    """Run the evaluation every this many environment steps (0: never)."""
    eval_episodes: int = 20
    """Episodes (500 steps each, run in parallel) per evaluation."""
    keep_candidates: int = 5
    """Keep the exported policies of this many evaluations that kept every limit without a
    fall, the lowest RMS v_x on the evaluation seed, as run_dir/candidates/policy_<steps>
    .safetensors (0: none). best_policy.safetensors needs a held-out confirmation too; the
    candidates let you check more seeds later (`sdac-eval --policy`, `sdac-ship
    --policy-file`) instead of losing a good checkpoint to the next update."""
    keep_best_checkpoint: bool = True
    """Whenever best_policy.safetensors is replaced, also write the full checkpoint (agent,
    replay, trainer state; ~110 MB with the default replay) at that evaluation as
    run_dir/best_checkpoint.safetensors, atomically, so a run can be branched from its best
    point (`--init-from run_dir/best_checkpoint.safetensors`) after it has moved on."""
    confirm_seeds: list[int] = field(default_factory=lambda: [CONFIRM_SEED])
    """Held-out evaluation seeds a best-policy candidate must also pass: an evaluation
    within every limit without a fall on the evaluation seed (EVAL_SEED) that beats the saved
    best is run on each of these seeds too, and saved as best_policy.safetensors only if
    every one of them keeps every limit without a fall; its score is the mean RMS v_x over
    all of its seeds. Each seed costs one more evaluation per candidate (about 5 s of 20
    Cassie episodes here). Keep them apart from the seeds a card reports as held-out
    (1, 2, 3), or those stop being held out."""
    checkpoint_every: int = 1
    """Write the checkpoint every this many episode rounds (checkpoints are taken at
    episode boundaries, where the fleet's state is fully given by the seed)."""
    resume: bool = True
    """Resume from run_dir/checkpoint.safetensors when it exists (with the settings stored
    in it: changed `sdac` fields are reported and ignored; use `init_from` to change them)."""
    init_from: str | None = None
    """Warm start (branch a run): when run_dir has no checkpoint yet, start from this
    checkpoint of another run (networks, optimisers, normaliser, replay, RNG, step counters,
    evaluation history and its CSV logs) with *this* run's SDAC settings, e.g. a cheaper
    critic schedule. The network architecture must match. None: start from scratch."""
    init_policy: str | None = None
    """Warm start the actor (weights and log-std) and the observation normaliser from a
    policy file, e.g. a shipped `policies/<robot>.safetensors` or a run's candidate, when
    run_dir has no checkpoint yet; critics, optimisers and replay start fresh (what a policy
    file does not hold). Pair with `critic_warmup_updates` so the fresh critics learn the
    policy's values before they steer it. The architecture must match, and the policy's robot
    must be this run's robot or one it is a variant of (RobotSpec.bases: e.g. the shipped
    Cassie policy on a stiffer-PD Cassie). None: off."""
    critic_warmup_updates: int = 0
    """This run_dir's first this many updates train the critics only (no policy step): for
    `init_policy`, whose critics start untrained, or for an `init_from` branch whose critics
    should first catch up with changed settings (counted from the update count it starts at).
    0: every update steps the policy."""
    log_std_max_schedule: dict[int, float] = field(default_factory=dict)
    """Anneal the cap of the actor's log σ: {N: L, ...} sets the cap to L from environment
    step N on (before the first N it is `sdac.log_std_max`); the network is unchanged, so
    where the head's raw log σ lies above L, σ = e^L. It takes effect at the first episode
    round (local fleet) or update (ROS actors) at or after N, and is a pure function of the
    step count, so a resumed run follows it too. Why: a policy that learned to walk under
    exploration noise σ can be toppled by that same noise once it walks faster, and then
    every update is a recovery step (Laikago recipe; session 14). {}: the cap stays fixed."""
    explorers: int = 0
    """How many robots of the local fleet (the last ones) act with a wider behaviour noise,
    σ_b = σ·e^Δ (Δ = explorer_log_std_offset), while the others act with the policy's σ.
    Data collection only: their transitions go to the same replay with their own behaviour
    log-probability log μ(a|s), so the critics' TD(λ) targets (truncated ratios π/μ) stay
    targets for the policy, and the critics see actions ±e^Δ·σ away from the mean, where
    the policy's own noise alone says little about ∂Q/∂a. Why: Cassie's gait falls under
    the noise a useful ∂Q/∂a needs (session 37). The logged fall_rate then counts the
    policy's robots only (fall_rate/explorers the others), and so do the assist and
    command-curriculum gates. 0: off (every robot acts with the policy, the paper)."""
    explorer_log_std_offset: float = 1.0
    """Δ ≥ 0 of `explorers`: their log σ is the policy's plus Δ (1.0: σ × 2.7)."""
    explorer_push: float = 0.0
    """η ≥ 0 of `explorers`: their pre-tanh mean moves by η along the unit ascent of the
    reward critics' mean, ∇_u Q̄_R(s, tanh u) (SDAC.act's mean_push; log μ is that shifted
    distribution's). So the explorers act roughly as a policy stepped along the reward
    critics would, and the critics see where that leads. Why: at Cassie's shipped gait the
    reward ascent tips the robots more than a random push while those critics, trained on a
    policy that rarely falls, do not foresee it (session 38). 0: off."""
    explorer_states: str = 'keep'
    """Whether the explorers' states enter the policy step ('keep' | 'drop'; no effect
    without explorers). The critics learn on every robot's transitions either way.
    - 'keep' (session 37): J and F_k are measured over every robot's states, so the
      explorers' falls (75-100 % per round at σ·e on Cassie) keep F_tilt above d and most
      updates are recovery steps, although the policy's own robots do not fall.
    - 'drop': J, F_k, their gradients, the Fisher products and the line search use the
      policy's own robots' states only (SDAC.set_policy_streams): the constraint measures
      the policy the step changes, while the critics' ∂Q/∂a still come from the wider
      actions."""
    step_check_robots: int = 0
    """A simulated test of every policy step, outside the paper's method (0: off, the
    paper). With n > 0 the line search's step ψ (the first fraction that passes the paper's
    KL, J and F_k tests) is taken only if a MuJoCo rollout of ψ, `step_check_steps` steps
    on n robots with the evaluation's commands and tilt indicator, lets no more robots fall
    than the same rollout of ψ_old (same seed: same commands, poses and noise); otherwise
    no step (log: step_check/vetoed, falls_old, falls_new; sdac_ros/training/step_check.py).
    Why: on Cassie the critics' surrogates miss the falls a reward step leads to (session
    38). Cost: two rollouts of n × step_check_steps env steps per policy step."""
    step_check_steps: int = 250
    """Control steps of each step-check rollout (250: 5 s)."""
    step_check_noise: float = 0.0
    """Action noise of the step-check rollouts as a multiple of the policy's σ (0: the
    deterministic policy, as evaluated; 1: the training noise)."""
    rollback_unsafe: bool = False
    """Roll the actor back to the last safe one, outside the paper's method (False: off, the
    paper). With it on, every periodic evaluation is also run on each of `confirm_seeds`;
    an actor that keeps every limit without a fall on all of those seeds is the new last
    safe actor (run_dir/last_safe_policy.safetensors, written atomically; at the start the
    actor of `init_policy` or `init_from`, if any), and one that falls or breaks a limit on
    any of them is replaced by the last safe actor, normaliser included (as `init_policy`
    loads it, so the normaliser then stays fixed). Critics, optimisers and replay are kept:
    the next branch starts from the safe actor with critics that have seen where the unsafe
    one led. Logged per evaluation as `rolled_back`, `rollback_kept`, `rollback_score` and
    `rollback_steps` (the step count of the actor in use after it). No effect before there
    is a safe actor. Why: Cassie's fragility builds up over ~50 policy
    steps, each far below what a per-step test resolves (session 39), while an evaluation
    every round sees it. Needs eval_every > 0 and the local collector (the topic collector
    runs no evaluations)."""
    rollback_margin: float | None = None
    """m ≥ 0 of `rollback_unsafe`, m/s: a safe actor whose score (the mean RMS v_x over the
    evaluation seed and `confirm_seeds`) is more than m above the lowest score of the run's
    kept actors is rolled back too, so the actor stays within m of the best it has been
    (the first kept actor sets the reference; with `init_policy` that is the evaluation at
    the end of the critic warm-up). None: only unsafe actors roll back."""
    rollback_backtrack: int = 0
    """n ≥ 0 of `rollback_unsafe`: before an actor θ is rolled back to the last safe θ_s,
    try θ_β = θ_s + β (θ − θ_s) for β = 1/2, 1/4, …, 1/2ⁿ (every actor and normaliser
    tensor; a rollback holds the normaliser fixed, so that is the segment between the two
    policies), each evaluated on the evaluation seed and every confirm seed (a try stops at
    the first seed it fails); the first that is kept (safe on all of them and within
    `rollback_margin`) becomes the actor and the last safe one, else θ_s comes back. It is the line search of a trust-region step with the
    evaluation as its acceptance test: a branch of 8 policy steps that went too far is cut
    back instead of thrown away. Each try costs one evaluation per seed. Logged as
    `backtrack_beta` (the β kept, 0 if none was), `backtrack_score` and `backtrack_rms_vx`
    (its RMS v_x on the evaluation seed). 0: off."""
    rollback_noise_falls: int | None = None
    """n ≥ 0 of `rollback_unsafe`: an actor that passes the deterministic judgement (and
    `rollback_margin`) is also run with its own noise, actions drawn from π(·|s), on the
    evaluation seed and every confirm seed, and so is the last safe actor, with the same
    draws (paired: same seeds, commands and noise; the draws are fresh at each evaluation,
    seeded by the seed and the step count, so no actor is kept for a lucky count on draws
    it is judged on again). It is kept only if it falls in at most n more of those episodes
    than the last safe actor, else it is rolled back (or backtracked; each backtrack point
    is judged the same way). With no safe actor yet the first safe one is kept. Why: Cassie's actors fall in about 0.5 % of their
    deterministic episodes, which a judgement of 80–160 episodes passes by luck (session
    41), but under their own noise they fall 3–10× as often, so the noisy count tells a
    more fragile actor from its anchor with the same episodes. Costs two more evaluations
    per seed for each actor that passes the rest. Logged as `noise_falls` (the evaluated
    actor's), `noise_ref_falls` (the last safe actor's) and `backtrack_noise_falls`.
    None: off (the deterministic judgement only)."""
    collector: str = 'local'
    """'local' (in-process fleet) or 'topic' (transitions arrive from ROS actors)."""
    tensorboard: bool = False
    """Also write TensorBoard scalars to run_dir/tb when torch.utils.tensorboard works."""

    def __post_init__(self) -> None:
        if self.num_envs < 1:
            raise ValueError(f'num_envs must be >= 1, got {self.num_envs}')
        if self.num_threads < 1:
            raise ValueError(f'num_threads must be >= 1, got {self.num_threads}')
        if self.total_steps < 0:
            raise ValueError(f'total_steps must be >= 0, got {self.total_steps}')
        if self.preset not in ('fast', 'paper'):
            raise ValueError(f"preset must be 'fast' or 'paper', got {self.preset!r}")
        if self.init_policy and self.init_from:
            raise ValueError('init_policy and init_from are exclusive: a checkpoint already '
                             'holds the actor')
        if self.critic_warmup_updates < 0:
            raise ValueError(f'critic_warmup_updates must be >= 0, got '
                             f'{self.critic_warmup_updates}')
        seeds = list(self.confirm_seeds) if isinstance(self.confirm_seeds, (list, tuple)) \
            else None
        if not seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0
                            for s in seeds):
            raise ValueError(f'confirm_seeds must be a non-empty list of integers >= 0, got '
                             f'{self.confirm_seeds!r}')
        if len(set(seeds)) != len(seeds) or EVAL_SEED in seeds:
            raise ValueError(f'confirm_seeds must be distinct and differ from the evaluation '
                             f'seed {EVAL_SEED}, got {seeds}')
        self.confirm_seeds = [int(s) for s in seeds]
        self.log_std_max_schedule = _step_schedule(self.log_std_max_schedule,
                                                   'log_std_max_schedule')
        if isinstance(self.explorers, bool) or not isinstance(self.explorers, int) \
                or not 0 <= self.explorers < self.num_envs:
            raise ValueError(f'explorers must be an integer in [0, num_envs) = [0, '
                             f'{self.num_envs}) (at least one robot acts with the policy), '
                             f'got {self.explorers!r}')
        delta = self.explorer_log_std_offset
        if isinstance(delta, bool) or not isinstance(delta, (int, float)) \
                or not (math.isfinite(delta) and delta >= 0.0):
            raise ValueError(f'explorer_log_std_offset must be finite and >= 0, got '
                             f'{self.explorer_log_std_offset!r}')
        push = self.explorer_push
        if isinstance(push, bool) or not isinstance(push, (int, float)) \
                or not (math.isfinite(push) and push >= 0.0):
            raise ValueError(f'explorer_push must be finite and >= 0, got '
                             f'{self.explorer_push!r}')
        if push > 0 and not self.explorers:
            raise ValueError('explorer_push needs explorers > 0 (it moves the explorers\' '
                             'mean)')
        if self.explorer_states not in ('keep', 'drop'):
            raise ValueError(f"explorer_states must be 'keep' or 'drop', got "
                             f"{self.explorer_states!r}")
        if self.explorers and self.collector != 'local':
            raise ValueError('explorers needs collector: local (the ROS actors act with the '
                             'policy)')
        for name, low in (('step_check_robots', 0), ('step_check_steps', 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ValueError(f'{name} must be an integer >= {low}, got {v!r}')
        noise = self.step_check_noise
        if isinstance(noise, bool) or not isinstance(noise, (int, float)) \
                or not (math.isfinite(noise) and noise >= 0.0):
            raise ValueError(f'step_check_noise must be finite and >= 0, got {noise!r}')
        if not isinstance(self.rollback_unsafe, bool):
            raise ValueError(f'rollback_unsafe must be true or false, got '
                             f'{self.rollback_unsafe!r}')
        if self.rollback_unsafe and not self.eval_every:
            raise ValueError('rollback_unsafe needs eval_every > 0 (it acts on the periodic '
                             'evaluations)')
        m = self.rollback_margin
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, float))
                              or not (math.isfinite(m) and m >= 0.0)):
            raise ValueError(f'rollback_margin must be None or finite and >= 0, got {m!r}')
        if m is not None and not self.rollback_unsafe:
            raise ValueError('rollback_margin needs rollback_unsafe: true')
        n = self.rollback_backtrack
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 20:
            raise ValueError(f'rollback_backtrack must be an integer in [0, 20], got {n!r}')
        if n and not self.rollback_unsafe:
            raise ValueError('rollback_backtrack needs rollback_unsafe: true')
        k = self.rollback_noise_falls
        if k is not None and (isinstance(k, bool) or not isinstance(k, int) or k < 0):
            raise ValueError(f'rollback_noise_falls must be None or an integer >= 0, got {k!r}')
        if k is not None and not self.rollback_unsafe:
            raise ValueError('rollback_noise_falls needs rollback_unsafe: true')
        if self.rollback_unsafe and self.collector != 'local':
            raise ValueError('rollback_unsafe needs collector: local (the topic collector runs '
                             'no evaluations)')
        if self.collector not in ('local', 'topic'):
            raise ValueError(f"collector must be 'local' or 'topic', got {self.collector!r}")
        if self.device not in ('auto', 'cpu', 'cuda') and not self.device.startswith('cuda:'):
            raise ValueError(f"device must be 'auto', 'cpu' or 'cuda[:i]', got {self.device!r}")

    @classmethod
    def from_dict(cls, values: dict[str, Any], source: str = 'config') -> 'TrainConfig':
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise KeyError(f'{source}: unknown training field(s) {unknown}; known: {sorted(names)}')
        return cls(**values)

    @classmethod
    def from_yaml(cls, path: str | Path, **overrides: Any) -> 'TrainConfig':
        """Fields of a training YAML, then `overrides` (None = keep the file's value).

        A recipe YAML may name `base: <file>` (relative to itself): it inherits every field
        of that file, its own fields replace the base's, and its `sdac` and `task` mappings
        are merged key by key into the base's (config/train_cassie.yaml is an example).
        """
        values = _read_train_yaml(Path(path), ())
        values.update({k: v for k, v in overrides.items() if v is not None})
        return cls.from_dict(values, source=str(path))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def log_std_cap(schedule: dict[int, float], steps: int, default: float) -> float:
    """The actor's log σ cap at `steps` environment steps under a log_std_max_schedule
    (`default`, the agent's own log_std_max, before its first step)."""
    cap = default
    for start, value in schedule.items():                     # ascending (see _step_schedule)
        if steps >= start:
            cap = value
    return cap


def _step_schedule(values: Any, name: str) -> dict[int, float]:
    """{env step: value} with int steps >= 0 (YAML / JSON keys may be strings of ints) and
    float values, sorted by step; ValueError naming the field on anything else."""
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise ValueError(f'{name} must be a mapping {{env step: value}}, got {values!r}')
    out: dict[int, float] = {}
    for key, value in values.items():
        try:
            step = int(key)
            if isinstance(key, (float, bool)) or step < 0:
                raise ValueError
        except (TypeError, ValueError):
            raise ValueError(f'{name}: steps must be integers >= 0, got {key!r}') from None
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise ValueError(f'{name}: the value at step {step} must be a finite number, '
                             f'got {value!r}')
        out[step] = float(value)
    return dict(sorted(out.items()))


#: training-YAML fields that a recipe merges key by key into its base's
_MERGED_FIELDS = ('sdac', 'task')


def _read_train_yaml(path: Path, seen: tuple[Path, ...]) -> dict[str, Any]:
    """The mapping of a training YAML with its `base:` chain resolved (cycles are an error)."""
    path = path.resolve()
    if path in seen:
        raise ValueError(f'{path}: base cycle ({" -> ".join(str(p) for p in (*seen, path))})')
    with open(path) as f:
        values = yaml.safe_load(f) or {}
    if not isinstance(values, dict):
        raise ValueError(f'{path}: expected a mapping of training fields')
    base = values.pop('base', None)
    if base is None:
        return values
    if not isinstance(base, str):
        raise ValueError(f'{path}: base must be a file name, got {base!r}')
    merged = _read_train_yaml(path.parent / base, (*seen, path))
    for key, value in values.items():
        if key in _MERGED_FIELDS and isinstance(value, dict):
            inherited = merged.get(key) or {}       # an empty `sdac:` in YAML reads as None
            if not isinstance(inherited, dict):
                raise ValueError(f'{path}: {key} of the base is not a mapping')
            merged[key] = {**inherited, **value}
        else:
            merged[key] = value
    return merged
