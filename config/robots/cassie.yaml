# Agility Robotics Cassie (biped, 10 actuated joints, 33.3 kg). Schema: sim_bridge/robot.py.
# Every number that also lives in the MJCF model (joint order, gains, limits, timestep) is
# cross-checked against it by sim_bridge.robot.load_robot. The model's leg is an open chain
# (tarsus welded to the shin, see the comment at the top of sim_bridge/models/cassie.xml).

# MJCF model file, resolved in sim_bridge/models (or a path relative to this file)
model: cassie.xml
# floating-base body; its free joint is the first joint of the model
base_body: pelvis
# actuated joints in the action order (= the model's actuator order); per leg: hip roll
# (about x), hip yaw (about z), hip pitch, knee and toe (all three about -y). The right hip
# roll and yaw axes are mirrored, so both legs share one range table: positive hip roll
# spreads the leg outwards, positive hip yaw turns the toes outwards, positive hip pitch
# swings the leg forwards; knee and toe angles are negative
joint_names: [left_hip_roll, left_hip_yaw, left_hip_pitch, left_knee, left_toe,
              right_hip_roll, right_hip_yaw, right_hip_pitch, right_knee, right_toe]
# joint target lower bounds, rad (= actuator ctrlrange low = joint range low):
# [-15, -22.5, -50, -164, -140] deg per leg
q_lower: [-0.261799, -0.392699, -0.872665, -2.862340, -2.443461,
          -0.261799, -0.392699, -0.872665, -2.862340, -2.443461]
# joint target upper bounds, rad (= actuator ctrlrange high = joint range high):
# [22.5, 22.5, 80, -37, -30] deg per leg
q_upper: [0.392699, 0.392699, 1.396263, -0.645772, -0.523599,
          0.392699, 0.392699, 1.396263, -0.645772, -0.523599]
# standing pose q_ref, rad: the robot's usual stand (hip pitch 0.4973, knee -1.1997, knees
# bent 69 deg), toe angle that puts the sole flat; base 1.008 m, CoM 0.879 m (> b = 0.7)
default_q: [0.0, 0.0, 0.4973, -1.1997, -1.5914,
            0.0, 0.0, 0.4973, -1.1997, -1.5914]
# PD stiffness at the joint, N m/rad (= position actuator kp): the robot's motor-side gains
# Kp = [100, 100, 88, 96, 50] times the gear ratios [25, 25, 16, 16, 50]
kp: [2500, 2500, 1408, 1536, 2500,
     2500, 2500, 1408, 1536, 2500]
# PD damping at the joint, N m s/rad (= actuator kv; no joint damping in the model):
# Kd = [10, 10, 8, 9.6, 5] times the gear ratios
kd: [250, 250, 128, 153.6, 250,
     250, 250, 128, 153.6, 250]
# joint torque limit, N m (= actuator forcerange): motor limits [4.5, 4.5, 12.2, 12.2, 0.9]
# N m times the gear ratios; clamps the whole PD torque (stiffness and damping terms)
torque_limit: [112.5, 112.5, 195.2, 195.2, 45,
               112.5, 112.5, 195.2, 195.2, 45]
# legs (order of every per-leg list)
leg_names: [left, right]
# foot geoms (flat box soles, 0.2 x 0.07 m) used for ground-contact detection
foot_geoms: [left_foot, right_foot]
# sites at the centre of each sole's underside (on the ground when standing)
foot_sites: [left_foot_site, right_foot_site]
# central-phase offsets phi_i0, rad: walk (the legs in antiphase)
gait_phase_offsets: [0, pi]
# b, m: cost C2 when the CoM height is <= b
com_height_threshold: 0.7
# cost C1 when the angle between the base z axis and the world z axis is >= this, deg
tilt_threshold_deg: 15
# per-episode uniform command ranges [lo, hi]: vx m/s, vy m/s, wz rad/s
command_ranges:
  vx: [-1.0, 1.0]
  vy: [0.0, 0.0]
  wz: [-0.5, 0.5]
# base height at reset, m (soles 2 mm above the ground in the standing pose)
init_height: 1.01
# base below this height counts as a fall, m (lying on the ground puts it near 0.1 m)
fall_height: 0.3
# physics step, s (= the model's option timestep)
timestep: 0.002
# physics steps per control step (control at 1 / (0.002 * 10) = 50 Hz)
substeps: 10
# left/right mirror image (used when the task's `mirror` is on; see sim_bridge/robot.py):
# left <-> right; the model's right hip roll and yaw axes are already mirrored (-x, -z),
# so every sign is +1
mirror:
  joints: [right_hip_roll, right_hip_yaw, right_hip_pitch, right_knee, right_toe,
           left_hip_roll, left_hip_yaw, left_hip_pitch, left_knee, left_toe]
  signs: [1, 1, 1, 1, 1,  1, 1, 1, 1, 1]
  legs: [right, left]
# per leg, the joint that pitches the sole about the base y axis (the ankle term of the task,
# TaskConfig.ankle_gains; checked against the model's joint axes)
ankle_joints: [left_toe, right_toe]
# per leg, the joints that swing the foot forwards (pitch) and sideways (roll): the swing-leg
# placement term of the task (TaskConfig.placement_gains; which way each moves its foot is
# read off the model)
placement_joints:
  pitch: [left_hip_pitch, right_hip_pitch]
  roll: [left_hip_roll, right_hip_roll]
