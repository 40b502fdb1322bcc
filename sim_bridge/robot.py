"""Robots as data: `config/robots/<name>.yaml` + `sim_bridge/models/<model>.xml` → RobotSpec.

A robot is described by one YAML file (schema below) and one MJCF model; nothing in the code
names a robot. `load_robot` reads the YAML, checks every field (types, array lengths against
the joint count) and cross-checks the YAML against the compiled MJCF model (joint, geom, site
and body names, actuator order, PD gains, torque limits, control ranges, timestep), so that a
YAML and a model that disagree fail at load time with an error naming the field and the file.

YAML schema (every field required; angles in rad unless the name says otherwise)::

    model: mini_cheetah.xml          # MJCF file: a name in sim_bridge/models, or a path
                                     # (absolute, or relative to the YAML file)
    base_body: base                  # floating-base body; its free joint is the model's first
    joint_names: [FR_hip, ...]       # n actuated joints = the action order = actuator order
    q_lower: [...]                   # (n,) joint target lower bounds, rad (= ctrlrange low)
    q_upper: [...]                   # (n,) joint target upper bounds, rad (= ctrlrange high)
    default_q: [...]                 # (n,) standing pose q_ref, rad
    kp: [...]                        # (n,) PD stiffness, N m/rad (= position actuator kp)
    kd: [...]                        # (n,) PD damping, N m s/rad (= joint damping + actuator kv)
    torque_limit: [...]              # (n,) |torque| limit, N m (= actuator forcerange)
    leg_names: [FR, FL, RR, RL]      # n_legs leg names, the order of every per-leg array
    foot_geoms: [...]                # (n_legs,) geom per leg used for ground contact
    foot_sites: [...]                # (n_legs,) site per leg at the foot centre
    gait_phase_offsets: [0, pi, pi, 0]  # (n_legs,) central-phase offsets phi_i0, rad
                                     # (numbers or expressions of pi such as 'pi/2')
    com_height_threshold: 0.3        # b, m: cost C2 when the CoM height is <= b
    tilt_threshold_deg: 15           # a, deg: cost C1 when angle(base z, world z) >= a
    command_ranges:                  # per-episode uniform command ranges (lo, hi)
      vx: [-1.0, 2.0]                #   forward velocity, m/s
      vy: [0.0, 0.0]                 #   lateral velocity, m/s
      wz: [-0.5, 0.5]                #   yaw rate, rad/s
    init_height: 0.40                # base height at reset, m (with default_q the feet must
                                     # rest on the ground, within -2 mm / +3 cm, and the
                                     # CoM over them: checked at load, _check_stance)
    fall_height: 0.15                # base below this height counts as a fall, m
    timestep: 0.002                  # physics step, s (= MJCF option timestep)
    substeps: 10                     # physics steps per control step

One field is optional: `mirror`, the robot's left/right mirror image (the reflection y → −y
of the base frame), used when the task mirrors the observation and action
(TaskConfig.mirror, the public code's trick for symmetric gaits)::

    mirror:
      joints: [FL_hip, FL_thigh, ...]  # (n,) per joint, the joint it maps to
      signs: [-1, 1, 1, ...]           # (n,) per joint, +1 or -1: mirrored q_i = sign_i·q[joint_i]
      legs: [FL, FR, RL, RR]           # (n_legs,) per leg, the leg it maps to

It must be an involution (mapping twice is the identity) and agree with the model: at the
model's reference pose, joint i's world axis reflected as an axial vector, (−x, y, −z),
equals sign_i × its mirror joint's axis, and its anchor reflected, (x, −y, z), equals the
mirror joint's anchor (checked by `check_against_model`).

A second optional field, `ankle_joints`, names per leg the joint that pitches its sole about
the base's y axis (for the ankle term of the task, TaskConfig.ankle_gains; robots with point
feet have none)::

    ankle_joints: [left_toe, right_toe]  # (n_legs,) one per leg, in leg order

Each must be an actuated joint of its own leg (the leg's foot site hangs below it) whose axis
at the model's reference pose is the base's y axis up to sign (checked by
`check_against_model`).

A third optional field, `placement_joints`, names per leg the joint that swings its foot
forwards/backwards and the one that swings it sideways (for the swing-leg placement term of
the task, TaskConfig.placement_gains)::

    placement_joints:
      pitch: [left_hip_pitch, right_hip_pitch]   # (n_legs,) one per leg, in leg order
      roll: [left_hip_roll, right_hip_roll]

Each must be an actuated joint of its own leg (the leg's foot site hangs below it; checked by
`check_against_model`); which way each one moves its foot is read off the model
(sdac_ros.task.placement).

A robot *variant* is a YAML with the extra field `base` (another robot YAML: a name in
config/robots, or a path relative to this file) that inherits every field of its base and
overrides some. The one model-held field a variant may change is `kp`: the model's position
actuators then take this kp (written into the MJCF spec when it is compiled, see
`model_spec`), and the cross-check runs against that edited model. Every other model-held
field (joint ranges, kd, torque limits, timestep) must still agree with the MJCF::

    base: laikago.yaml
    kp: [200, 200, ...]              # the MJCF's actuators get kp 200 instead of 100

A variant keeps the names of its base chain (RobotSpec.bases), so a policy trained on a base
robot can warm-start training on the variant (TrainConfig.init_policy) and be scored on it
(`sdac-eval`); RobotSpec.takes_policy_of says which policies fit.

A model may hold passive joints besides the actuated ones. Those tied to an actuated joint
by a linear MJCF joint equality (a closed linkage such as cassie_coupled.xml's tarsus) are
set from it wherever a pose is written (sim_bridge.couplings); they are never in the
action or the observation.
"""
from __future__ import annotations

import ast
import dataclasses
import math
import operator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from sim_bridge.paths import models_dir, robots_dir

__all__ = ['RobotSpec', 'RobotConfigError', 'UnknownRobotError', 'load_robot', 'known_robots',
           'load_policy_robot', 'check_against_model', 'model_spec', 'spec_summary',
           'REQUIRED_FIELDS', 'COMMAND_KEYS', 'OPTIONAL_FIELDS', 'Mirror']

# YAML fields, all required (see the module docstring for units and meaning)
REQUIRED_FIELDS: tuple[str, ...] = (
    'model', 'base_body', 'joint_names', 'q_lower', 'q_upper', 'default_q', 'kp', 'kd',
    'torque_limit', 'leg_names', 'foot_geoms', 'foot_sites', 'gait_phase_offsets',
    'com_height_threshold', 'tilt_threshold_deg', 'command_ranges', 'init_height',
    'fall_height', 'timestep', 'substeps')
# YAML fields that may be left out
OPTIONAL_FIELDS: tuple[str, ...] = ('mirror', 'ankle_joints', 'placement_joints')
# keys of command_ranges, in the command vector's order [vx, vy, wz]
COMMAND_KEYS: tuple[str, ...] = ('vx', 'vy', 'wz')

_JOINT_ARRAYS = ('q_lower', 'q_upper', 'default_q', 'kp', 'kd', 'torque_limit')
_LEG_NAME_LISTS = ('foot_geoms', 'foot_sites')
_TOL = 1e-9  # tolerance of YAML ↔ MJCF numeric cross-checks


class RobotConfigError(ValueError):
    """A robot YAML that is malformed or disagrees with its MJCF model."""


class UnknownRobotError(RobotConfigError, KeyError):
    """A robot name with no config/robots/<name>.yaml (message lists the known robots)."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ''


@dataclass(frozen=True, eq=False)
class Mirror:
    """The left/right mirror image of a robot as index maps (see the module docstring)."""

    joints: np.ndarray
    """(n,) int: mirrored q_i = signs_i · q[joints_i]."""
    signs: np.ndarray
    """(n,) ±1."""
    legs: np.ndarray
    """(n_legs,) int: leg i of the mirror image is leg legs_i of the robot."""


@dataclass(frozen=True, eq=False)
class RobotSpec:
    """Everything the simulator and the task need to know about one robot (read-only)."""

    name: str
    """Robot name (the YAML file's stem)."""
    model_path: Path
    """Absolute path of the MJCF model."""
    base_body: str
    """Name of the floating-base body (free joint first in the model)."""
    joint_names: tuple[str, ...]
    """(n,) actuated joints in the action order (= actuator order in the model)."""
    q_lower: np.ndarray
    """(n,) joint target lower bounds, rad."""
    q_upper: np.ndarray
    """(n,) joint target upper bounds, rad."""
    default_q: np.ndarray
    """(n,) standing pose q_ref, rad."""
    kp: np.ndarray
    """(n,) PD stiffness, N·m/rad."""
    kd: np.ndarray
    """(n,) PD damping, N·m·s/rad."""
    torque_limit: np.ndarray
    """(n,) actuator torque limit, N·m."""
    leg_names: tuple[str, ...]
    """(n_legs,) leg names; the order of every per-leg array."""
    foot_geoms: tuple[str, ...]
    """(n_legs,) geom per leg used for ground-contact detection."""
    foot_sites: tuple[str, ...]
    """(n_legs,) site per leg at the foot centre."""
    gait_phase_offsets: np.ndarray
    """(n_legs,) central-phase offsets phi_i0, rad."""
    com_height_threshold: float
    """b, m: C2 = 1[CoM height <= b]."""
    tilt_threshold: float
    """a, rad: C1 = 1[angle(base z, world z) >= a]."""
    command_ranges: Mapping[str, tuple[float, float]]
    """{'vx', 'vy', 'wz'} → (lo, hi) uniform per-episode command range (m/s, m/s, rad/s)."""
    init_height: float
    """Base height at reset, m."""
    fall_height: float
    """Base below this height counts as a fall, m."""
    timestep: float
    """Physics step, s."""
    substeps: int
    """Physics steps per control step."""
    source: Path
    """The YAML file this spec was read from."""
    actuator_kp_from_yaml: bool = False
    """True for a variant that overrides `kp`: the model's position actuators get `kp`."""
    bases: tuple[str, ...] = ()
    """For a variant, the names of the robots it inherits from (its `base` chain), nearest
    first; () for a robot of its own. A policy of a base robot may warm-start training on
    the variant and be scored on it (`takes_policy_of`): same joints, observation and action
    layout."""
    mirror: Mirror | None = None
    """The left/right mirror image (optional YAML field `mirror`), or None."""
    ankle_joints: tuple[int, ...] | None = None
    """Per leg, the index (into joint_names) of the joint that pitches its sole about the base
    y axis (optional YAML field `ankle_joints`), or None."""
    placement_joints: tuple[tuple[int, ...], tuple[int, ...]] | None = None
    """(pitch, roll): per leg, the indices (into joint_names) of the joints that swing its
    foot forwards and sideways (optional YAML field `placement_joints`), or None."""

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def n_legs(self) -> int:
        return len(self.leg_names)

    @property
    def control_dt(self) -> float:
        """Control period = substeps × timestep, s."""
        return self.substeps * self.timestep

    def takes_policy_of(self, robot: str) -> bool:
        """Whether a policy trained on `robot` (a name) fits this robot: it is this robot or
        one in its base chain (same joints, observation and action layout)."""
        return robot == self.name or robot in self.bases


def known_robots() -> list[str]:
    """Names of the robots with a config/robots/<name>.yaml, sorted."""
    return sorted(p.stem for p in robots_dir().glob('*.yaml'))


def _resolve_yaml(name_or_path: str | Path) -> Path:
    """A robot name → its YAML path; a path to a YAML file → itself."""
    text = str(name_or_path)
    looks_like_path = (isinstance(name_or_path, Path) or text.endswith(('.yaml', '.yml'))
                       or '/' in text or '\\' in text)
    if looks_like_path:
        path = Path(name_or_path).expanduser().resolve()
        if not path.is_file():
            raise FileNotFoundError(f'robot YAML file {path} does not exist')
        return path
    path = robots_dir() / f'{text}.yaml'
    if not path.is_file():
        raise UnknownRobotError(
            f'unknown robot {text!r}; known robots: {", ".join(known_robots()) or "(none)"} '
            f'(config files in {robots_dir()})')
    return path


_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv}


def _angle_expr(value: Any, where: str) -> float:
    """A number, or a string such as 'pi', '-pi/2', '3*pi/4' (only numbers, pi, + - * /)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if not isinstance(value, str):
        raise RobotConfigError(f'{where}: expected a number or an expression of pi, got {value!r}')

    def ev(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id == 'pi':
            return math.pi
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            return -ev(node.operand) if isinstance(node.op, ast.USub) else ev(node.operand)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            return _BINOPS[type(node.op)](ev(node.left), ev(node.right))
        raise ValueError(node)

    try:
        return ev(ast.parse(value.strip(), mode='eval'))
    except (SyntaxError, ValueError, ZeroDivisionError):
        raise RobotConfigError(f'{where}: cannot read {value!r} as an angle '
                               f'(use a number or e.g. pi, -pi/2, 3*pi/4)') from None


class _Reader:
    """Typed access to the YAML fields; every error names the field and the file."""

    def __init__(self, raw: Mapping[str, Any], path: Path):
        self.raw, self.path = raw, path

    def err(self, field: str, msg: str) -> RobotConfigError:
        return RobotConfigError(f'{self.path}: field {field!r}: {msg}')

    def get(self, field: str) -> Any:
        if field not in self.raw:
            raise RobotConfigError(f'{self.path}: missing required field {field!r}')
        return self.raw[field]

    def number(self, field: str, positive: bool = False) -> float:
        v = self.get(field)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.err(field, f'expected a finite number, got {v!r}')
        if positive and v <= 0:
            raise self.err(field, f'must be > 0, got {v!r}')
        return float(v)

    def names(self, field: str, length: int | None = None) -> tuple[str, ...]:
        v = self.get(field)
        if not isinstance(v, (list, tuple)) or not all(isinstance(s, str) and s for s in v):
            raise self.err(field, f'expected a list of names, got {v!r}')
        if length is not None and len(v) != length:
            raise self.err(field, f'expected {length} names, got {len(v)}')
        if len(set(v)) != len(v):
            raise self.err(field, f'duplicate names in {v!r}')
        return tuple(v)

    def array(self, field: str, length: int, angles: bool = False) -> np.ndarray:
        v = self.get(field)
        if not isinstance(v, (list, tuple)):
            raise self.err(field, f'expected a list of {length} numbers, got {v!r}')
        if len(v) != length:
            raise self.err(field, f'expected {length} values (one per joint/leg), got {len(v)}')
        if angles:
            out = np.array([_angle_expr(x, f'{self.path}: field {field!r}') for x in v])
        else:
            if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
                raise self.err(field, f'expected numbers, got {v!r}')
            out = np.array(v, dtype=np.float64)
        if not np.all(np.isfinite(out)):
            raise self.err(field, f'non-finite value in {v!r}')
        out.setflags(write=False)
        return out


def _read_yaml(path: Path) -> Mapping[str, Any]:
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise RobotConfigError(f'{path}: not valid YAML: {e}') from None
    if not isinstance(raw, dict):
        raise RobotConfigError(f'{path}: expected a mapping of fields at the top level')
    return raw


def _resolve_model(model: Any, yaml_path: Path) -> Path:
    if not isinstance(model, str) or not model:
        raise RobotConfigError(f'{yaml_path}: field \'model\': expected a file name, '
                               f'got {model!r}')
    p = Path(model).expanduser()
    candidates = [p] if p.is_absolute() else [models_dir() / p, yaml_path.parent / p]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    raise FileNotFoundError(f'{yaml_path}: field \'model\': model file {model!r} not found '
                            f'(looked in {", ".join(str(c) for c in candidates)})')


def _read_with_base(path: Path,
                    depth: int = 0) -> tuple[dict[str, Any], bool, tuple[str, ...]]:
    """The YAML's fields with those of its `base` chain filled in, whether a variant in
    the chain overrides kp (which the model then takes), and the names (file stems) of the
    chain's base robots, nearest first."""
    raw = dict(_read_yaml(path))
    if 'base' not in raw:
        return raw, False, ()
    if depth >= 8:
        raise RobotConfigError(f'{path}: field \'base\': more than 8 levels of base robots '
                               '(a cycle?)')
    base = raw.pop('base')
    if not isinstance(base, str) or not base:
        raise RobotConfigError(f'{path}: field \'base\': expected a robot name or YAML file, '
                               f'got {base!r}')
    rel = (path.parent / base) if base.endswith(('.yaml', '.yml')) else base
    base_path = _resolve_yaml(rel)
    if base_path == path:
        raise RobotConfigError(f'{path}: field \'base\': a robot cannot be its own base')
    merged, kp_override, bases = _read_with_base(base_path, depth + 1)
    if 'model' in merged and 'model' not in raw:   # the base's model, relative to the base
        merged['model'] = str(_resolve_model(merged['model'], base_path))
    merged.update(raw)
    return merged, kp_override or 'kp' in raw, (base_path.stem, *bases)


def model_spec(spec: RobotSpec):
    """The robot's MJCF as a mujoco.MjSpec, with a variant's kp written into its position
    actuators (gain kp, bias −kp: τ = kp·(target − q) − kd·q̇)."""
    import mujoco
    mjs = mujoco.MjSpec.from_file(str(spec.model_path))
    if spec.actuator_kp_from_yaml:
        acts = list(mjs.actuators)
        if len(acts) != spec.n_joints:
            raise RobotConfigError(f'{spec.source}: field \'kp\': {spec.n_joints} joints but '
                                   f'the model has {len(acts)} actuators')
        for act, kp in zip(acts, spec.kp):
            act.gainprm[0] = float(kp)
            act.biasprm[1] = -float(kp)
    return mjs


def load_robot(name_or_path: str | Path) -> RobotSpec:
    """Read, check and return the RobotSpec of a robot name or a YAML file path.

    Raises FileNotFoundError (YAML or model file missing), UnknownRobotError (a name with no
    YAML; lists the known robots) or RobotConfigError (a missing/malformed field or a
    disagreement with the MJCF model; names the field and the file).
    """
    path = _resolve_yaml(name_or_path)
    raw, kp_from_yaml, bases = _read_with_base(path)
    r = _Reader(raw, path)
    unknown = sorted(set(r.raw) - set(REQUIRED_FIELDS) - set(OPTIONAL_FIELDS))
    if unknown:
        raise RobotConfigError(f'{path}: unknown field(s) {unknown}; allowed fields: '
                               f'{", ".join(REQUIRED_FIELDS + OPTIONAL_FIELDS)}')
    for field in REQUIRED_FIELDS:  # report the first missing field before any other check
        r.get(field)

    model_path = _resolve_model(r.get('model'), path)
    base_body = r.get('base_body')
    if not isinstance(base_body, str) or not base_body:
        raise r.err('base_body', f'expected a body name, got {base_body!r}')
    joint_names = r.names('joint_names')
    n = len(joint_names)
    if n == 0:
        raise r.err('joint_names', 'needs at least one joint')
    arrays = {f: r.array(f, n) for f in _JOINT_ARRAYS}
    leg_names = r.names('leg_names')
    n_legs = len(leg_names)
    if n_legs == 0:
        raise r.err('leg_names', 'needs at least one leg')
    feet = {f: r.names(f, n_legs) for f in _LEG_NAME_LISTS}
    phases = r.array('gait_phase_offsets', n_legs, angles=True)

    lo, hi, q0 = arrays['q_lower'], arrays['q_upper'], arrays['default_q']
    if np.any(lo >= hi):
        raise r.err('q_lower', f'must be below q_upper for every joint: {lo} vs {hi}')
    if np.any((q0 < lo) | (q0 > hi)):
        bad = [joint_names[i] for i in np.flatnonzero((q0 < lo) | (q0 > hi))]
        raise r.err('default_q', f'outside [q_lower, q_upper] for joint(s) {bad}')
    for f in ('kp', 'torque_limit'):
        if np.any(arrays[f] <= 0):
            raise r.err(f, 'must be > 0 for every joint')
    if np.any(arrays['kd'] < 0):
        raise r.err('kd', 'must be >= 0 for every joint')

    cr = r.get('command_ranges')
    if not isinstance(cr, dict) or set(cr) != set(COMMAND_KEYS):
        raise r.err('command_ranges', f'expected a mapping with exactly the keys {COMMAND_KEYS}, '
                                      f'got {cr!r}')
    command_ranges: dict[str, tuple[float, float]] = {}
    for k in COMMAND_KEYS:
        v = cr[k]
        ok = (isinstance(v, (list, tuple)) and len(v) == 2
              and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                      and math.isfinite(x) for x in v) and v[0] <= v[1])
        if not ok:
            raise r.err('command_ranges', f'{k}: expected [lo, hi] with lo <= hi, got {v!r}')
        command_ranges[k] = (float(v[0]), float(v[1]))

    b = r.number('com_height_threshold', positive=True)
    tilt_deg = r.number('tilt_threshold_deg', positive=True)
    if tilt_deg >= 180:
        raise r.err('tilt_threshold_deg', f'must be < 180, got {tilt_deg}')
    init_height = r.number('init_height', positive=True)
    fall_height = r.number('fall_height')
    if fall_height >= init_height:
        raise r.err('fall_height', f'must be below init_height ({init_height}), '
                                   f'got {fall_height}')
    timestep = r.number('timestep', positive=True)
    substeps = r.get('substeps')
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise r.err('substeps', f'expected an integer >= 1, got {substeps!r}')

    spec = RobotSpec(
        name=path.stem, model_path=model_path, base_body=base_body, joint_names=joint_names,
        q_lower=lo, q_upper=hi, default_q=q0, kp=arrays['kp'], kd=arrays['kd'],
        torque_limit=arrays['torque_limit'], leg_names=leg_names,
        foot_geoms=feet['foot_geoms'], foot_sites=feet['foot_sites'],
        gait_phase_offsets=phases, com_height_threshold=b,
        tilt_threshold=math.radians(tilt_deg), command_ranges=command_ranges,
        init_height=init_height, fall_height=fall_height, timestep=timestep,
        substeps=substeps, source=path, actuator_kp_from_yaml=kp_from_yaml,
        bases=bases)
    model = _compile(spec)
    check_against_model(spec, model)
    # the optional fields, read once the names are known to be the model's
    extra: dict[str, Any] = {}
    if 'mirror' in r.raw:
        extra['mirror'] = _read_mirror(r, joint_names, leg_names, lo, hi, q0)
    if 'ankle_joints' in r.raw:
        names = r.names('ankle_joints', len(leg_names))
        if any(a not in joint_names for a in names):
            raise r.err('ankle_joints', f'expected {len(leg_names)} distinct names from '
                                        f'joint_names, got {list(names)}')
        extra['ankle_joints'] = tuple(joint_names.index(a) for a in names)
    if 'placement_joints' in r.raw:
        extra['placement_joints'] = _read_placement(r, joint_names, leg_names)
    if extra:
        spec = dataclasses.replace(spec, **extra)
        check_against_model(spec, model)
    return spec


def load_policy_robot(info: Mapping[str, Any]) -> RobotSpec:
    """The RobotSpec a policy was trained on, from its `info` (sdac_ros.agent.Policy.info).

    `info['robot']` is a name in config/robots or a robot YAML path (an agent checkpoint keeps
    its run's `robot` setting as given). A policy file written by the trainer keeps the robot's
    name, and, in `robot_file`, the YAML it was trained with: a run on a robot YAML outside
    config/robots (a variant under runs/, say) is found through it while that file exists.
    Raises UnknownRobotError naming both when neither resolves, KeyError without `robot`.
    """
    name = info['robot']
    try:
        return load_robot(name)
    except UnknownRobotError:
        file = info.get('robot_file')
        if file and Path(file).is_file():
            return load_robot(file)
        where = f'; the robot YAML it was trained with, {file}, is gone' if file else ''
        raise UnknownRobotError(
            f'the policy was trained on robot {name!r}, which is not in {robots_dir()}{where}: '
            f'pass that robot\'s YAML') from None


def _read_placement(r: _Reader, joint_names, leg_names) -> tuple[tuple[int, ...], ...]:
    """The optional `placement_joints` field {pitch: [...], roll: [...]} as index tuples."""
    v = r.get('placement_joints')
    if not isinstance(v, dict) or set(v) != {'pitch', 'roll'}:
        raise r.err('placement_joints', f'expected a mapping with keys pitch and roll, got {v!r}')
    out = []
    for key in ('pitch', 'roll'):
        names = v[key]
        if (not isinstance(names, (list, tuple)) or len(names) != len(leg_names)
                or len(set(names)) != len(names)
                or any(not isinstance(n, str) or n not in joint_names for n in names)):
            raise r.err('placement_joints', f'{key}: expected {len(leg_names)} distinct names '
                                            f'from joint_names, got {names!r}')
        out.append(tuple(joint_names.index(n) for n in names))
    if set(out[0]) & set(out[1]):
        raise r.err('placement_joints', 'a joint cannot be both a pitch and a roll joint')
    return tuple(out)


def _read_mirror(r: _Reader, joint_names, leg_names, lo, hi, q0) -> Mirror:
    """The optional `mirror` field as index maps; checks it is an involution that maps the
    joint limits and the standing pose onto themselves (lower_i = s_i·lower_j for s_i = +1,
    lower_i = −upper_j for s_i = −1; q0_i = s_i·q0_j)."""
    m = r.get('mirror')
    if not isinstance(m, dict) or set(m) != {'joints', 'signs', 'legs'}:
        raise r.err('mirror', f'expected a mapping with exactly the keys joints, signs, legs, '
                              f'got {m!r}')
    sub = _Reader({f'mirror.{k}': v for k, v in m.items()}, r.path)

    def index(key: str, names) -> np.ndarray:
        got = sub.names(f'mirror.{key}', len(names))
        missing = [x for x in got if x not in names]
        if missing:
            raise r.err('mirror', f'{key}: unknown name(s) {missing}; expected names from '
                                  f'{list(names)}')
        return np.array([names.index(x) for x in got], dtype=np.int64)

    joints, legs = index('joints', joint_names), index('legs', leg_names)
    signs = sub.array('mirror.signs', len(joint_names))
    if not np.all(np.abs(signs) == 1.0):
        raise r.err('mirror', f'signs must be +1 or -1, got {list(signs)}')
    idx = np.arange(len(joint_names))
    if np.any(joints[joints] != idx) or np.any(signs * signs[joints] != 1.0) \
            or np.any(legs[legs] != np.arange(len(leg_names))):
        raise r.err('mirror', 'must be an involution: joint i → j needs j → i with the same '
                              'sign, and leg i → j needs j → i')
    m_lo = np.where(signs > 0, lo[joints], -hi[joints])
    m_hi = np.where(signs > 0, hi[joints], -lo[joints])
    bad = np.flatnonzero((np.abs(m_lo - lo) > 1e-6) | (np.abs(m_hi - hi) > 1e-6)
                         | (np.abs(signs * q0[joints] - q0) > 1e-6))
    if bad.size:
        raise r.err('mirror', f'the mirror image of joint(s) {[joint_names[i] for i in bad]} '
                              f'has other limits [q_lower, q_upper] or another default_q')
    for a in (joints, signs, legs):
        a.setflags(write=False)
    return Mirror(joints=joints, signs=signs, legs=legs)


def _check_mirror(spec: RobotSpec, model, jids, err) -> None:
    """The mirror map against the model's geometry at its reference pose qpos0."""
    import mujoco
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    m = spec.mirror
    axial, polar = np.array([-1.0, 1.0, -1.0]), np.array([1.0, -1.0, 1.0])
    base = np.asarray(data.xpos[_mj_id(model, mujoco.mjtObj.mjOBJ_BODY, spec.base_body)])
    for i, jid in enumerate(jids):
        j = jids[m.joints[i]]
        if not np.allclose(axial * data.xaxis[jid], m.signs[i] * data.xaxis[j], atol=1e-6):
            raise err('mirror', f'{spec.joint_names[i]}: its axis reflected is not '
                                f'{m.signs[i]:+.0f} × the axis of {spec.joint_names[m.joints[i]]}')
        if not np.allclose(polar * (data.xanchor[jid] - base), data.xanchor[j] - base,
                           atol=1e-6):
            raise err('mirror', f'{spec.joint_names[i]}: its anchor reflected is not the '
                                f'anchor of {spec.joint_names[m.joints[i]]}')


def _compile(spec: RobotSpec):
    """The robot's compiled MjModel (RobotConfigError if it does not compile)."""
    try:
        return model_spec(spec).compile()
    except ValueError as e:
        raise RobotConfigError(f'{spec.source}: model {spec.model_path} does not compile: '
                               f'{e}') from None


def _mj_id(model, objtype, name: str) -> int:
    import mujoco
    return mujoco.mj_name2id(model, objtype, name)


def check_against_model(spec: RobotSpec, model=None) -> None:
    """Cross-check a RobotSpec against its compiled MJCF model; RobotConfigError on mismatch.

    Checks: base body with a free joint that is the model's first joint; every joint, foot
    geom and foot site exists; actuator i is a position actuator (gain kp, bias -kp, gear 1)
    on joint_names[i]; kd = joint damping + actuator kv; forcerange = ±torque_limit;
    ctrlrange = [q_lower, q_upper]; default_q inside the joint's range; timestep matches;
    the optional mirror map matches the model's joint axes and anchors; the reset pose
    (default_q at init_height, upright) stands (`_check_stance`).
    """
    import mujoco
    src = spec.source
    if model is None:
        model = _compile(spec)
    O = mujoco.mjtObj

    def err(field: str, msg: str) -> RobotConfigError:
        return RobotConfigError(f'{src}: field {field!r}: {msg} (model {spec.model_path.name})')

    bid = _mj_id(model, O.mjOBJ_BODY, spec.base_body)
    if bid < 0:
        raise err('base_body', f'no body named {spec.base_body!r}')
    if (model.body_jntnum[bid] < 1 or model.body_jntadr[bid] != 0
            or int(model.jnt_type[0]) != int(mujoco.mjtJoint.mjJNT_FREE)):
        raise err('base_body', f'body {spec.base_body!r} must carry a free joint that is the '
                               f'first joint of the model')
    if not np.isclose(model.opt.timestep, spec.timestep, rtol=0, atol=_TOL):
        raise err('timestep', f'{spec.timestep} but the model has {model.opt.timestep}')

    jids = []
    for j in spec.joint_names:
        jid = _mj_id(model, O.mjOBJ_JOINT, j)
        if jid < 0:
            raise err('joint_names', f'no joint named {j!r}')
        if int(model.jnt_type[jid]) not in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                           int(mujoco.mjtJoint.mjJNT_SLIDE)):
            raise err('joint_names', f'joint {j!r} must be a hinge or slide joint')
        jids.append(jid)
    for field in _LEG_NAME_LISTS:
        objtype = O.mjOBJ_GEOM if field == 'foot_geoms' else O.mjOBJ_SITE
        for nm in getattr(spec, field):
            if _mj_id(model, objtype, nm) < 0:
                raise err(field, f'no {"geom" if field == "foot_geoms" else "site"} named {nm!r}')

    n = spec.n_joints
    if model.nu != n:
        raise err('joint_names', f'{n} joints but the model has {model.nu} actuators '
                                 f'(one position actuator per joint, in the same order)')
    for i, (jname, jid) in enumerate(zip(spec.joint_names, jids)):
        if int(model.actuator_trntype[i]) != int(mujoco.mjtTrn.mjTRN_JOINT) \
                or model.actuator_trnid[i, 0] != jid:
            raise err('joint_names', f'actuator {i} must drive joint {jname!r} (actuator order '
                                     f'= joint order = action order)')
        kp = spec.kp[i]
        g, bp = model.actuator_gainprm[i], model.actuator_biasprm[i]
        if (int(model.actuator_gaintype[i]) != int(mujoco.mjtGain.mjGAIN_FIXED)
                or int(model.actuator_biastype[i]) != int(mujoco.mjtBias.mjBIAS_AFFINE)
                or not np.isclose(model.actuator_gear[i, 0], 1.0)
                or int(model.actuator_dyntype[i]) != int(mujoco.mjtDyn.mjDYN_NONE)):
            raise err('kp', f'actuator {i} ({jname}) must be a position actuator with gear 1')
        if abs(g[0] - kp) > _TOL or abs(bp[1] + kp) > _TOL or abs(bp[0]) > _TOL:
            raise err('kp', f'{jname}: kp {kp} but the model actuator has gain {g[0]}, '
                            f'bias {bp[1]}')
        kd_model = model.dof_damping[model.jnt_dofadr[jid]] - bp[2]
        if abs(kd_model - spec.kd[i]) > _TOL:
            raise err('kd', f'{jname}: kd {spec.kd[i]} but the model has joint damping + '
                            f'actuator kv = {kd_model}')
        lim = spec.torque_limit[i]
        fr = model.actuator_forcerange[i]
        if (not model.actuator_forcelimited[i] or abs(fr[0] + lim) > _TOL
                or abs(fr[1] - lim) > _TOL):
            raise err('torque_limit', f'{jname}: {lim} but the model actuator forcerange is '
                                      f'{list(fr)} (forcelimited='
                                      f'{bool(model.actuator_forcelimited[i])})')
        cr = model.actuator_ctrlrange[i]
        if (not model.actuator_ctrllimited[i] or abs(cr[0] - spec.q_lower[i]) > _TOL
                or abs(cr[1] - spec.q_upper[i]) > _TOL):
            raise err('q_lower', f'{jname}: [q_lower, q_upper] = '
                                 f'[{spec.q_lower[i]}, {spec.q_upper[i]}] but the model '
                                 f'actuator ctrlrange is {list(cr)}')
        if model.jnt_limited[jid]:
            jr = model.jnt_range[jid]
            if not jr[0] - _TOL <= spec.default_q[i] <= jr[1] + _TOL:
                raise err('default_q', f'{jname}: {spec.default_q[i]} outside the model '
                                       f'joint range {list(jr)}')
    if spec.mirror is not None:
        _check_mirror(spec, model, jids, err)
    if spec.ankle_joints is not None:
        _check_ankles(spec, model, jids, err)
    _check_stance(spec, model, err)
    if spec.placement_joints is not None:
        for joints in spec.placement_joints:
            for leg, j in enumerate(joints):
                if not _moves_site(model, jids[j], spec.foot_sites[leg]):
                    raise err('placement_joints', f'{spec.joint_names[j]} does not move the '
                                                  f'foot site {spec.foot_sites[leg]} of leg '
                                                  f'{spec.leg_names[leg]}')


#: reset pose: how far below / above the ground a foot geom's lowest point may be, m
STANCE_PENETRATION_MAX = 0.002
STANCE_GAP_MAX = 0.03


def _foot_points(model, data, gid: int) -> np.ndarray:
    """(k, 3) world points that bound foot geom `gid`: a box's 8 corners; a cylinder's two
    end circles (8 points each); a capsule's as well, plus its two end spheres' lowest
    points; a sphere's (or any other shape's bounding sphere's) lowest point and its 4
    horizontal extremes."""
    import mujoco
    G = mujoco.mjtGeom
    t, size = int(model.geom_type[gid]), model.geom_size[gid]
    p, R = np.asarray(data.geom_xpos[gid]), np.asarray(data.geom_xmat[gid]).reshape(3, 3)
    if t == int(G.mjGEOM_BOX):
        local = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * size
        return p + local @ R.T
    if t in (int(G.mjGEOM_CAPSULE), int(G.mjGEOM_CYLINDER)):
        r, h = size[0], size[1]
        a = np.arange(8) * np.pi / 4
        ring = np.column_stack([r * np.cos(a), r * np.sin(a)])
        local = np.concatenate([np.column_stack([ring, np.full(8, z)]) for z in (-h, h)])
        pts = p + local @ R.T
        if t == int(G.mjGEOM_CAPSULE):
            ends = p + np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]) @ R.T
            pts = np.concatenate([pts, ends - [0.0, 0.0, r]])
        return pts
    r = size[0] if t == int(G.mjGEOM_SPHERE) else float(model.geom_rbound[gid])
    return p + np.array([[0, 0, -r], [r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0]])


def _inside_hull(pt: np.ndarray, pts: np.ndarray) -> bool:
    """Whether 2-D point `pt` lies in the convex hull of the 2-D points `pts` (monotone
    chain hull; on the boundary counts as inside)."""
    P = sorted(set(map(tuple, np.round(pts, 9))))
    if len(P) < 3:
        return False

    def half(points):
        h = []
        for q in points:
            while len(h) >= 2 and ((h[-1][0] - h[-2][0]) * (q[1] - h[-2][1])
                                   - (h[-1][1] - h[-2][1]) * (q[0] - h[-2][0])) <= 0:
                h.pop()
            h.append(q)
        return h[:-1]
    hull = half(P) + half(P[::-1])                  # counter-clockwise
    for a, b in zip(hull, hull[1:] + hull[:1]):
        if (b[0] - a[0]) * (pt[1] - a[1]) - (b[1] - a[1]) * (pt[0] - a[0]) < -1e-12:
            return False
    return True


def _check_stance(spec: RobotSpec, model, err) -> None:
    """The reset pose stands: with the base upright at init_height and the joints at
    default_q (passive joints by their couplings), every foot geom's lowest point is within
    [-STANCE_PENETRATION_MAX, STANCE_GAP_MAX] of the ground (z = 0), and the centre of mass
    projects into the convex hull of the foot geoms (the static support polygon). A variant
    that moves default_q or init_height (a crouch, say) without the other would otherwise
    reset its robots into the ground, into the air, or toppling."""
    import mujoco
    from sim_bridge.couplings import JointCouplings
    data = mujoco.MjData(model)
    q = model.qpos0.copy()
    q[0:3] = (0.0, 0.0, spec.init_height)
    q[3:7] = (1.0, 0.0, 0.0, 0.0)
    jq = [model.jnt_qposadr[_mj_id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
          for j in spec.joint_names]
    q[jq] = spec.default_q
    JointCouplings(model, spec.joint_names).apply(q[None], q[None, jq])
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    feet = []
    for name in spec.foot_geoms:
        pts = _foot_points(model, data, _mj_id(model, mujoco.mjtObj.mjOBJ_GEOM, name))
        low = float(pts[:, 2].min())
        if not -STANCE_PENETRATION_MAX <= low <= STANCE_GAP_MAX:
            where = 'below' if low < 0 else 'above'
            raise err('init_height', f'at init_height {spec.init_height} m and default_q the '
                                     f'foot geom {name!r} reaches {abs(low):.4f} m {where} '
                                     f'the ground (allowed: {STANCE_PENETRATION_MAX} below, '
                                     f'{STANCE_GAP_MAX} above); move init_height with '
                                     f'default_q')
        feet.append(pts[:, :2])
    com = data.subtree_com[_mj_id(model, mujoco.mjtObj.mjOBJ_BODY, spec.base_body)]
    if not _inside_hull(com[:2], np.concatenate(feet)):
        raise err('default_q', f'the standing pose puts the centre of mass at x, y = '
                               f'{com[0]:.4f}, {com[1]:.4f} m, outside the support polygon '
                               f'of the foot geoms {list(spec.foot_geoms)}: the robot '
                               f'would topple at reset')


def _check_ankles(spec: RobotSpec, model, jids, err) -> None:
    """Each ankle joint at the reference pose: axis along the base y axis, foot site below."""
    import mujoco
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    base = _mj_id(model, mujoco.mjtObj.mjOBJ_BODY, spec.base_body)
    R = np.asarray(data.xmat[base]).reshape(3, 3)          # base -> world
    for leg, j in enumerate(spec.ankle_joints):
        name, jid = spec.joint_names[j], jids[j]
        axis = R.T @ np.asarray(data.xaxis[jid])            # in the base frame
        if abs(axis[1]) < 0.99:
            raise err('ankle_joints', f'{name}: its axis in the base frame is '
                                      f'{np.round(axis, 3).tolist()}, not the y axis')
        if not _moves_site(model, jid, spec.foot_sites[leg]):
            raise err('ankle_joints', f'{name} does not move the foot site '
                                      f'{spec.foot_sites[leg]} of leg {spec.leg_names[leg]}')


def _moves_site(model, jid: int, site: str) -> bool:
    """Whether joint `jid` is an ancestor of the body that carries `site`."""
    import mujoco
    body = model.site_bodyid[_mj_id(model, mujoco.mjtObj.mjOBJ_SITE, site)]
    while body != 0 and body != model.jnt_bodyid[jid]:
        body = model.body_parentid[body]
    return body != 0


def spec_summary(spec: RobotSpec) -> str:
    """A one-line human-readable summary (for logs)."""
    return (f'{spec.name}: {spec.n_joints} joints, {spec.n_legs} legs, '
            f'dt {spec.timestep} s × {spec.substeps}, model {spec.model_path.name}')
