# MIT Mini-Cheetah (quadruped, 12 actuated joints, 8.97 kg). Schema: sim_bridge/robot.py.
# Every number that also lives in the MJCF model (joint order, gains, limits, timestep) is
# cross-checked against it by sim_bridge.robot.load_robot.

# MJCF model file, resolved in sim_bridge/models (or a path relative to this file)
model: mini_cheetah.xml
# floating-base body; its free joint is the first joint of the model
base_body: base
# actuated joints in the action order (= the model's actuator order); per leg: hip ab/ad
# (about x; positive moves the foot to +y, i.e. left, on every leg), thigh pitch and knee
# (both about -y; the standing pose has the thigh slightly back and the knee slightly folded)
joint_names: [FR_hip, FR_thigh, FR_calf,
              FL_hip, FL_thigh, FL_calf,
              RR_hip, RR_thigh, RR_calf,
              RL_hip, RL_thigh, RL_calf]
# joint target lower bounds, rad (= actuator ctrlrange low = joint range low)
q_lower: [-0.75, -1.0, 0.0,  -0.75, -1.0, 0.0,  -0.75, -1.0, 0.0,  -0.75, -1.0, 0.0]
# joint target upper bounds, rad (= actuator ctrlrange high = joint range high)
q_upper: [0.75, 1.5, 2.8,  0.75, 1.5, 2.8,  0.75, 1.5, 2.8,  0.75, 1.5, 2.8]
# standing pose q_ref, rad: feet under the hips, base 0.394 m, CoM 0.33 m (> b = 0.3)
default_q: [0.0, -0.2, 0.45,  0.0, -0.2, 0.45,  0.0, -0.2, 0.45,  0.0, -0.2, 0.45]
# PD stiffness, N m/rad (= position actuator kp)
kp: [50, 50, 50,  50, 50, 50,  50, 50, 50,  50, 50, 50]
# PD damping, N m s/rad (= joint damping in the model)
kd: [2.5, 2.5, 2.5,  2.5, 2.5, 2.5,  2.5, 2.5, 2.5,  2.5, 2.5, 2.5]
# actuator torque limit, N m (= actuator forcerange)
torque_limit: [100, 100, 100,  100, 100, 100,  100, 100, 100,  100, 100, 100]
# legs: front right, front left, rear right, rear left (order of every per-leg list)
leg_names: [FR, FL, RR, RL]
# foot geoms (spheres, r = 0.015 m) used for ground-contact detection
foot_geoms: [FR_foot, FL_foot, RR_foot, RL_foot]
# sites at the foot centres
foot_sites: [FR_foot_site, FL_foot_site, RR_foot_site, RL_foot_site]
# central-phase offsets phi_i0, rad: trot (diagonal pairs FR+RL and FL+RR in phase)
gait_phase_offsets: [0, pi, pi, 0]
# b, m: cost C2 when the CoM height is <= b
com_height_threshold: 0.3
# cost C1 when the angle between the base z axis and the world z axis is >= this, deg
tilt_threshold_deg: 15
# per-episode uniform command ranges [lo, hi]: vx m/s, vy m/s, wz rad/s
command_ranges:
  vx: [-1.0, 2.0]
  vy: [0.0, 0.0]
  wz: [-0.5, 0.5]
# base height at reset, m (feet just touching the ground in the standing pose)
init_height: 0.395
# base below this height counts as a fall, m (lying on the belly puts it at 0.05 m)
fall_height: 0.15
# physics step, s (= the model's option timestep)
timestep: 0.002
# physics steps per control step (control at 1 / (0.002 * 10) = 50 Hz)
substeps: 10
# left/right mirror image (used when the task's `mirror` is on; see sim_bridge/robot.py):
# FR <-> FL, RR <-> RL; the hip ab/ad joints turn about x, so their angles change sign
mirror:
  joints: [FL_hip, FL_thigh, FL_calf,  FR_hip, FR_thigh, FR_calf,
           RL_hip, RL_thigh, RL_calf,  RR_hip, RR_thigh, RR_calf]
  signs: [-1, 1, 1,  -1, 1, 1,  -1, 1, 1,  -1, 1, 1]
  legs: [FL, FR, RL, RR]
