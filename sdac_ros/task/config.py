"""Configuration of the locomotion task (supplement section B, eq. 19-20).

Robot-specific numbers (joint limits, gains, gait phase offsets, thresholds b and 15°,
command ranges) are data in `config/robots/<name>.yaml` (`sim_bridge.robot.RobotSpec`);
this dataclass only holds what is the same for every robot.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from sim_bridge.robot import COMMAND_KEYS

__all__ = ['TaskConfig', 'COST_NAMES']

#: names of the K = 3 cost signals of eq. 20, in this order
COST_NAMES: tuple[str, ...] = ('tilt', 'com_height', 'contact_timing')


@dataclass(frozen=True)
class TaskConfig:
    """Task settings shared by every robot; the defaults are the paper's."""

    episode_length: int = 500
    """Control steps per episode (50 Hz → 10 s); the episode then ends as `truncated`."""

    gait_frequency: float = 10.0
    """f in φ_i(t) = φ_i0 + f·t, rad/s (central phases, eq. 19 context)."""

    action_filter: float = 0.25
    """β of the first-order action filter a_f ← (1 − β)·a_f + β·a (0.25 → 0.75/0.25)."""

    reward_scale: float = -0.1
    """Overall factor of eq. 20: R = scale·(lin + ang + power_weight·power)."""

    lin_vel_weight: float = 1.0
    """Weight of ‖v_xy − v_xy^cmd‖² inside the bracket of eq. 20 (paper: 1)."""

    ang_vel_weight: float = 1.0
    """Weight of (ω_z − ω_z^cmd)² inside the bracket of eq. 20 (paper: 1)."""

    power_weight: float = 1e-3
    """Weight of the power term Σ_i |τ_i·q̇_i| (W) inside the bracket of eq. 20."""

    cost_limits: tuple[float, float, float] = (0.025, 0.025, 0.4)
    """Per-step cost-rate limits d_k·(1 − γ) for (tilt, com_height, contact_timing)."""

    tilt_cost_ramp_deg: float = 0.0
    """w of a graded training surrogate of the tilt cost (0 = off, the paper's indicator):
    C1' = clip((θ − (a − w))/w, 0, 1), θ the angle between the base z-axis and the world
    z-axis, a the robot's threshold (15°), w in degrees. C1' ≥ C1 everywhere (both are 1 from
    a on), so a policy that keeps E[ΣγᵗC1'] within d keeps eq. 20's constraint too; the ramp
    lets the cost critics see a lean before it becomes a fall. A deviation from the paper's
    cost, for training only: the evaluation (sdac_ros/training/evaluate.py) and the run
    analysis always score eq. 20's C1. w must not exceed a (the step raises ValueError)."""

    use_trajectory_generator: bool = False
    """Add a reference foot lift in phase with the gait clock to q_ref (off = paper)."""

    foot_lift_height: float = 0.05
    """Peak reference foot lift of the trajectory generator, m (used only when it is on)."""

    stride_gain: float = 0.0
    """g of the command-driven stride of the trajectory generator (sdac_ros/task/trajectory.py):
    in the planned stance each reference foot sweeps backwards at g·(v_x^cmd − ω_z^cmd·y_i);
    0 = foot lift only (the reference pose does not step). Used only when the TG is on."""

    attitude_gains: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    """(k_φ, k_φ̇, k_θ, k_θ̇) of a levelling term (all 0 = off, the paper), added to the action
    before the action filter (in action units: joint offsets / (upper − lower)): each foot's
    target is lifted by Δz_i = (k_φ·φ + k_φ̇·ω_x)·y_i − (k_θ·θ + k_θ̇·ω_y)·x_i
    (φ, θ roll and pitch from the observed gravity, ω the base angular velocity, (x_i, y_i)
    the foot's position in the base frame at the standing pose, m), i.e. the stance legs
    push the low side up. A deviation from the paper's task (the reference then has
    feedback, as in policies modulating trajectory generators); it makes the open-loop trot
    survive exploration noise (session-9 record). Units: k_φ, k_θ 1; k_φ̇, k_θ̇ s."""

    ankle_gains: tuple[float, float] = (0.0, 0.0)
    """(k_θ, k_θ̇) of an ankle term (both 0 = off, the paper), added to the action before the
    action filter like the levelling term: each leg's ankle joint (the robot's `ankle_joints`,
    sim_bridge/robot.py) turns its sole about the base's +y axis by k_θ·θ + k_θ̇·ω_y rad
    (θ the pitch from the observed gravity, positive nose-down; ω_y the base pitch rate).
    The ankle strategy of biped balance: with k_θ̇ > 0 the sole presses its toe down while the
    base pitches forward. A deviation from the paper's task, for robots with flat feet: it
    makes Cassie's open-loop stepping survive 4x the exploration noise (session-10 record).
    Units: k_θ 1, k_θ̇ s. Needs the robot's `ankle_joints`."""

    placement_gains: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """(c_d, k_vy, k_φ) of a swing-leg placement term (all 0 = off, the paper), added to the
    action before the action filter like the ankle term: each swinging leg's placement pitch
    joint moves its foot forwards by c_d·d_x (d_x the CoM ahead of the stance foot along the
    heading, m) and its roll joint moves it to the left by k_vy·v_y + k_φ·φ (v_y the lateral
    base velocity, φ the roll), in joint radians (sdac_ros/task/placement.py). A deviation
    from the paper's task for bipeds with a higher foot lift; it lets Cassie step 2 cm high
    under exploration noise (session-21 record). Units: c_d rad/m, k_vy rad·s/m, k_φ 1.
    Needs the robot's `placement_joints`."""

    mirror: bool = False
    """Left/right mirroring (the public code's; off here by default, as the shipped
    Mini-Cheetah policy was trained without it): while sin φ_0 < 0 (the second half of leg
    0's gait cycle) the policy sees the robot's mirror image — legs swapped, lateral and yaw
    quantities negated — and its action is mapped back, so one network drives both halves
    of a symmetric gait. Needs the robot's `mirror` data (sim_bridge/robot.py)."""

    resample_commands: bool = True
    """Draw a new command per episode from the robot's command ranges; else `fixed_command`."""

    fixed_command: tuple[float, float, float] = (1.0, 0.0, 0.0)
    """(v_x m/s, v_y m/s, ω_z rad/s) used for every episode when resample_commands is off."""

    observation_noise_std: float = 0.0
    """Std of additive Gaussian noise on every observation entry (0 = off, the paper)."""

    push_interval: float = 0.0
    """Mean time between random pushes of each standing robot in training, s (0 = off, the
    paper): per control step a robot is pushed with probability Δt/T (a Poisson process of
    mean interval T, Δt the control period), and a push adds Δv ~ U(−p, p) to each of its
    base's horizontal world velocities (p = `push_velocity`). A training-distribution choice
    only, like the command focus (the push-robot practice of legged-robot RL): the robots
    visit leaning and stumbling states that the policy must recover from, so the critics
    see the fall hazard before the falls. The evaluation (sdac_ros/training/evaluate.py)
    never pushes; the reward, costs and SDAC are unchanged."""

    push_velocity: float = 0.0
    """p, m/s: the half-width of each push's uniform velocity change (see push_interval)."""

    assist_gains: tuple[float, float] = (0.0, 0.0)
    """(k_p N m/rad, k_d N m s/rad) of a training harness on the base (0, 0 = off, the
    paper): a torque τ = s·(k_p·(z_b × ẑ) − k_d·ω_h) on the base body in world axes, held over
    each control step. z_b is the base z axis in the world (|z_b × ẑ| = sin θ, θ the tilt:
    τ turns the base back upright, never about the yaw axis), ω_h the horizontal part of
    the base's world angular velocity, s the assist scale (see assist_anneal_steps). The
    virtual-assistant curriculum of Yu, Turk & Liu (2018, "Learning symmetric and low-energy
    locomotion"): a biped whose balance is held up can explore striding gaits without
    falling, and as s falls to 0 the policy takes the balance over. A training-distribution
    choice only: the evaluation, the video and the bridge node never assist; the reward,
    costs and SDAC are unchanged. Local collector only (topic-mode training: none).
    Stability: τ is computed once per control step and held for its Δt = 20 ms, an explicit
    feedback on the base, so k_d·Δt must stay well below the base's effective inertia about
    its tilt axes. Cassie: (800, 80) is stable, (1600, 160) diverges within 0.2 s (the
    fleet then resets the robots with an 'unstable physics' warning)."""

    assist_anneal_steps: int = 0
    """The trainer sets s = max(0, 1 − t/A) at each round, t its env steps so far, A this
    (0 = s stays 1: the harness is never removed). See assist_gains."""

    assist_fall_target: float = 0.0
    """0 = the linear schedule above. f > 0: a gated schedule instead, s starting at 1;
    after each training round the trainer lowers s by Δ = (the round's env steps)/A when at
    most a share f of the round's episodes fell, and raises it by Δ otherwise (s in [0, 1];
    kept in the checkpoint). So s falls at most as fast as the linear schedule, and only while
    the policy keeps its fleet up with less help (the curriculum of Yu et al. advances on the
    policy's performance too). Needs assist_anneal_steps > 0."""

    assist_deadband_deg: float = 0.0
    """θ₀ in degrees (0 = off: the harness is a spring about upright). θ₀ > 0 makes the
    harness a wall: it acts only while the tilt θ exceeds θ₀, with
    τ = s·(k_p·(1 − sin θ₀/sin θ)·(z_b × ẑ) − k_d·ω_h) (the spring's pull on sin θ − sin θ₀),
    and on every step whose s' is past θ₀ the training tilt cost is 1 (C1 = max(C1,
    1[θ' > θ₀])). So a robot that would fall leans on the wall instead and the episode goes
    on, while the cost critics see each such step as a fall-like cost: a fall becomes a
    costly, survivable lean, and the policy is free inside the band. Needs assist_gains;
    training only, like them (the evaluation scores eq. 20's C1 without any harness)."""

    assist_torque_max: float = 0.0
    """τ_max, N m (0 = no cap): the harness torque's norm is saturated at τ_max, τ ←
    τ·min(1, τ_max/|τ|). The harness is an explicit feedback held over a 20 ms control step,
    so a collapsing robot, whose effective inertia about the base is small, can make the
    damping k_d·ω_h overshoot and diverge: session 25's walled Cassie (800, 80) drove a base to
    77 → 232 rad/s within two steps, 6,300 → 19,500 N m of harness torque, and a fall-step
    reward of −94 that the fallen robot then repeated. The cap bounds that step; fallen robots
    get no harness torque at all. Cassie under the wall (800, 80, θ₀ = 6°), 32 robots × 1,500
    steps of a σ = e⁻³ policy (bench/probe_harness.py): uncapped, each of its 8 falls was
    such a blow-up (|τ| up to 15,600 N m, 99.9th percentile 457); τ_max = 300 / 600 / 1,000
    gave 10 / 6 / 9 falls and no blow-up (tilt cost 0.068 / 0.037 / 0.066, uncapped 0.055).
    The spring alone gives at most k_p·(1 − sin θ₀). Needs assist_gains."""

    command_focus_fraction: float = 0.0
    """Fraction of the training episodes whose command is drawn uniformly from
    `command_focus_ranges` instead of the robot's full command ranges (0 = off, the paper).
    A training-distribution choice only: the evaluation (sdac_ros/training/evaluate.py)
    always draws from the full ranges, and the reward, costs and SDAC are unchanged."""

    command_focus_ranges: dict | None = None
    """{vx | vy | wz: [lo, hi]} sub-ranges for the focused episodes (m/s, rad/s; each inside
    the robot's range, checked by LocomotionEnv); keys left out use the full range."""

    command_curriculum_steps: int = 0
    """T, env steps (0 = off, the paper): a command curriculum in training. Each episode's
    command, drawn as above, is multiplied by a scale c ∈ (0, 1]: the training distribution
    is U(c·lo, c·hi) per command, c = c₀ + (1 − c₀)·min(1, t/T) at the trainer's env step t
    (c₀ = `command_curriculum_start`), or the gated schedule below. The command curriculum of
    legged-robot RL (e.g. Rudin et al. 2022): the fleet first learns to balance and track
    slow commands, where it rarely falls, and the range widens as it learns. A
    training-distribution choice only, like the command focus: the evaluation draws from the
    full ranges; the reward, costs and SDAC are unchanged. Local collector only."""

    command_curriculum_start: float = 0.25
    """c₀ ∈ (0, 1]: the command scale at the first step (see command_curriculum_steps)."""

    command_curriculum_fall_target: float = 0.0
    """0 = the linear schedule above. f > 0: gated instead: c starts at c₀, and after each
    training round the trainer raises it by Δ = (1 − c₀)·(round env steps)/T when at most a
    share f of the round's episodes fell, and holds it otherwise (kept in the checkpoint). So
    the range widens at most as fast as the linear schedule, and only while the fleet stays
    up."""

    #: training-distribution choices and training surrogates, with the values that turn
    #: them off: evaluations, videos and run analyses score the task without them
    TRAINING_ONLY = {'command_focus_fraction': 0.0, 'tilt_cost_ramp_deg': 0.0,
                     'command_curriculum_steps': 0, 'command_curriculum_fall_target': 0.0,
                     'push_interval': 0.0, 'push_velocity': 0.0,
                     'assist_gains': (0.0, 0.0), 'assist_anneal_steps': 0,
                     'assist_fall_target': 0.0, 'assist_deadband_deg': 0.0,
                     'assist_torque_max': 0.0}

    def for_evaluation(self, **changes) -> 'TaskConfig':
        """This task as it is scored: the TRAINING_ONLY fields off (commands from the full
        ranges, eq. 20's tilt indicator, no pushes, no assist), then `changes`."""
        return replace(self, **{**self.TRAINING_ONLY, **changes})

    def assist_scale(self, steps: int) -> float:
        """s of the training assist after `steps` env steps: max(0, 1 − steps/A), or 1 for
        A = assist_anneal_steps = 0 (see assist_gains)."""
        if self.assist_anneal_steps <= 0:
            return 1.0
        return max(0.0, 1.0 - steps / self.assist_anneal_steps)

    def command_scale(self, steps: int) -> float:
        """c of the command curriculum after `steps` env steps under the linear schedule:
        c₀ + (1 − c₀)·min(1, steps/T), or 1 when off (see command_curriculum_steps)."""
        if self.command_curriculum_steps <= 0:
            return 1.0
        c0 = self.command_curriculum_start
        return c0 + (1.0 - c0) * min(1.0, steps / self.command_curriculum_steps)

    def next_command_scale(self, scale: float, round_steps: int, fall_share: float) -> float:
        """c after a training round of `round_steps` env steps in which a share `fall_share`
        of the episodes fell, under the gated schedule: raised by Δ = (1 − c₀)·round_steps/T
        when fall_share ≤ command_curriculum_fall_target, else held."""
        if fall_share > self.command_curriculum_fall_target:
            return scale
        delta = (1.0 - self.command_curriculum_start) * round_steps / self.command_curriculum_steps
        return min(1.0, scale + delta)

    def next_assist_scale(self, scale: float, round_steps: int, fall_share: float) -> float:
        """s after a training round of `round_steps` env steps in which a share `fall_share`
        of the episodes fell, under the gated schedule (assist_fall_target > 0): s ∓ Δ with
        Δ = round_steps / assist_anneal_steps, lowered when fall_share ≤ the target."""
        delta = round_steps / self.assist_anneal_steps
        step = -delta if fall_share <= self.assist_fall_target else delta
        return min(1.0, max(0.0, scale + step))

    def __post_init__(self) -> None:
        # YAML and JSON give lists: store the tuple fields as tuples, so that a config read
        # from a file compares equal to the same config built in code
        for name in _TUPLE_FIELDS:
            value = getattr(self, name)
            if isinstance(value, list):
                object.__setattr__(self, name, tuple(value))
        if self.episode_length < 1:
            raise ValueError(f'episode_length must be >= 1, got {self.episode_length}')
        if not 0.0 < self.action_filter <= 1.0:
            raise ValueError(f'action_filter must be in (0, 1], got {self.action_filter}')
        if len(self.cost_limits) != len(COST_NAMES):
            raise ValueError(f'cost_limits needs {len(COST_NAMES)} values, '
                             f'got {len(self.cost_limits)}')
        if len(self.fixed_command) != 3:
            raise ValueError(f'fixed_command needs 3 values, got {len(self.fixed_command)}')
        if self.foot_lift_height < 0.0:
            raise ValueError(f'foot_lift_height must be >= 0, got {self.foot_lift_height}')
        if self.stride_gain < 0.0:
            raise ValueError(f'stride_gain must be >= 0, got {self.stride_gain}')
        if not (math.isfinite(self.push_interval) and self.push_interval >= 0.0):
            raise ValueError('push_interval must be a finite time >= 0 (s; 0 = no pushes), '
                             f'got {self.push_interval!r}')
        if not (math.isfinite(self.push_velocity) and self.push_velocity >= 0.0):
            raise ValueError('push_velocity must be a finite speed >= 0 (m/s), '
                             f'got {self.push_velocity!r}')
        if (self.push_interval > 0.0) != (self.push_velocity > 0.0):
            raise ValueError('pushes need both push_interval > 0 and push_velocity > 0 '
                             f'(got {self.push_interval!r} s and {self.push_velocity!r} m/s)')
        if len(self.assist_gains) != 2 or not all(
                math.isfinite(float(k)) and float(k) >= 0.0 for k in self.assist_gains):
            raise ValueError('assist_gains needs 2 finite values >= 0 (k_p N m/rad, '
                             f'k_d N m s/rad), got {self.assist_gains!r}')
        if (isinstance(self.assist_anneal_steps, bool)
                or not isinstance(self.assist_anneal_steps, int)
                or self.assist_anneal_steps < 0):
            raise ValueError('assist_anneal_steps must be an integer >= 0 (env steps; '
                             f'0 = never removed), got {self.assist_anneal_steps!r}')
        if not 0.0 <= self.assist_fall_target <= 1.0:
            raise ValueError('assist_fall_target must be a share in [0, 1] (0 = the linear '
                             f'schedule), got {self.assist_fall_target!r}')
        if not (math.isfinite(self.assist_deadband_deg)
                and 0.0 <= self.assist_deadband_deg < 90.0):
            raise ValueError('assist_deadband_deg must be an angle in [0, 90) degrees (0 = '
                             f'off), got {self.assist_deadband_deg!r}')
        if not (math.isfinite(self.assist_torque_max) and self.assist_torque_max >= 0.0):
            raise ValueError('assist_torque_max must be a torque >= 0 N m (0 = no cap), '
                             f'got {self.assist_torque_max!r}')
        harness = any(float(k) > 0.0 for k in self.assist_gains)
        if self.assist_torque_max > 0.0 and not harness:
            raise ValueError('assist_torque_max > 0 needs a harness: set assist_gains')
        if self.assist_deadband_deg > 0.0 and not harness:
            raise ValueError('assist_deadband_deg > 0 needs a harness: set assist_gains')
        if self.assist_fall_target > 0.0 and self.assist_anneal_steps <= 0:
            raise ValueError('assist_fall_target > 0 needs assist_anneal_steps > 0 (the '
                             'step of the gated schedule is round steps / assist_anneal_steps)')
        if (isinstance(self.command_curriculum_steps, bool)
                or not isinstance(self.command_curriculum_steps, int)
                or self.command_curriculum_steps < 0):
            raise ValueError('command_curriculum_steps must be an integer >= 0 (env steps; '
                             f'0 = off), got {self.command_curriculum_steps!r}')
        if not (math.isfinite(self.command_curriculum_start)
                and 0.0 < self.command_curriculum_start <= 1.0):
            raise ValueError('command_curriculum_start must be a scale in (0, 1], '
                             f'got {self.command_curriculum_start!r}')
        if not 0.0 <= self.command_curriculum_fall_target <= 1.0:
            raise ValueError('command_curriculum_fall_target must be a share in [0, 1] (0 = '
                             f'the linear schedule), got {self.command_curriculum_fall_target!r}')
        if self.command_curriculum_fall_target > 0.0 and self.command_curriculum_steps <= 0:
            raise ValueError('command_curriculum_fall_target > 0 needs '
                             'command_curriculum_steps > 0 (the gated step is '
                             '(1 - start) * round steps / command_curriculum_steps)')
        if not 0.0 <= self.command_focus_fraction <= 1.0:
            raise ValueError('command_focus_fraction must be in [0, 1], '
                             f'got {self.command_focus_fraction}')
        if self.command_focus_ranges is not None:
            if not isinstance(self.command_focus_ranges, dict):
                raise ValueError('command_focus_ranges must be a mapping {vx|vy|wz: [lo, hi]}, '
                                 f'got {self.command_focus_ranges!r}')
            for key, rng in self.command_focus_ranges.items():
                if key not in COMMAND_KEYS:
                    raise ValueError(f'command_focus_ranges: unknown command {key!r} '
                                     f'(expected one of {COMMAND_KEYS})')
                if (not isinstance(rng, (list, tuple)) or len(rng) != 2
                        or not float(rng[0]) <= float(rng[1])):
                    raise ValueError(f'command_focus_ranges[{key!r}] must be [lo, hi] with '
                                     f'lo <= hi, got {rng!r}')
        if self.command_focus_fraction > 0.0 and not self.command_focus_ranges:
            raise ValueError('command_focus_fraction > 0 needs command_focus_ranges')
        if len(self.attitude_gains) != 4 or not all(
                math.isfinite(float(k)) for k in self.attitude_gains):
            raise ValueError('attitude_gains needs 4 finite values (k_roll, k_roll_rate, '
                             f'k_pitch, k_pitch_rate), got {self.attitude_gains!r}')
        if len(self.ankle_gains) != 2 or not all(
                math.isfinite(float(k)) for k in self.ankle_gains):
            raise ValueError('ankle_gains needs 2 finite values (k_pitch, k_pitch_rate), '
                             f'got {self.ankle_gains!r}')
        if len(self.placement_gains) != 3 or not all(
                math.isfinite(float(k)) for k in self.placement_gains):
            raise ValueError('placement_gains needs 3 finite values (c_d, k_vy, k_roll), '
                             f'got {self.placement_gains!r}')
        if not (math.isfinite(self.tilt_cost_ramp_deg) and self.tilt_cost_ramp_deg >= 0.0):
            raise ValueError('tilt_cost_ramp_deg must be a finite angle >= 0 (degrees), '
                             f'got {self.tilt_cost_ramp_deg!r}')
        if self.observation_noise_std < 0.0:
            raise ValueError('observation_noise_std must be >= 0, '
                             f'got {self.observation_noise_std}')


#: TaskConfig fields held as tuples
_TUPLE_FIELDS = ('cost_limits', 'attitude_gains', 'ankle_gains', 'placement_gains',
                 'assist_gains', 'fixed_command')
