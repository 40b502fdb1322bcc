<!--
  MIT Mini-Cheetah, written for sdac_ros from the robot's published numbers.
  Primitive collision shapes only (box body, capsule links, sphere feet); the robot's links
  never collide with each other, only with the ground (collision classes below).
  Leg order FR, FL, RR, RL; per leg: hip ab/ad (x axis), thigh pitch and knee pitch
  (both about -y, so a positive thigh angle swings the foot forward and a positive knee
  angle folds the shank forward under the thigh).
  PD control: position actuators (kp = 50, bias -kp) plus joint damping (kd = 2.5),
  force-limited to +-100 N m; the control is constant over the 10 physics substeps.
  The numbers in this file are mirrored in config/robots/mini_cheetah.yaml (checked at load).
-->
<mujoco model="mini_cheetah">
  <compiler angle="radian" autolimits="true"/>
  <!-- 2 ms physics; Newton solver with elliptic friction cones and a raised impratio keeps
       the stance feet from slipping. Keep MuJoCo's default solver iteration counts: fewer
       line-search iterations (e.g. 10) leave the elliptic-cone friction unconverged and the
       stance feet creep by centimetres per second. -->
  <option timestep="0.002" solver="Newton" cone="elliptic" impratio="5" integrator="Euler"/>

  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>

  <default>
    <!-- leg joints: rotor armature, dry friction, viscous damping = the PD's kd -->
    <joint type="hinge" armature="0.01" frictionloss="0.02" damping="2.5"/>
    <!-- robot geoms: collide with the ground only (type 2 never meets affinity 1 of another
         robot geom) -->
    <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001"
          rgba="0.6 0.6 0.65 1"/>
    <site size="0.005" rgba="1 0 0 1" group="4"/>
    <position kp="50" forcerange="-100 100"/>
    <default class="abad">
      <joint axis="1 0 0" range="-0.75 0.75"/>
      <position ctrlrange="-0.75 0.75"/>
    </default>
    <default class="hip_pitch">
      <joint axis="0 -1 0" range="-1.0 1.5"/>
      <position ctrlrange="-1.0 1.5"/>
    </default>
    <default class="knee">
      <joint axis="0 -1 0" range="0.0 2.8"/>
      <position ctrlrange="0.0 2.8"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.015" rgba="0.1 0.1 0.1 1"/>
    </default>
  </default>

  <asset>
    <texture name="ground_grid" type="2d" builtin="checker" rgb1="0.25 0.3 0.35"
             rgb2="0.45 0.5 0.55" width="512" height="512"/>
    <material name="ground_mat" texture="ground_grid" texrepeat="8 8" texuniform="true"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 4" dir="0.2 0.3 -1" diffuse="0.8 0.8 0.8"/>
    <!-- the ground: type 1 meets the robot's affinity 1, affinity 2 meets the robot's type 2 -->
    <geom name="ground" type="plane" size="0 0 0.05" material="ground_mat"
          contype="1" conaffinity="2" condim="3" friction="1.0 0.005 0.0001"/>

    <body name="base" pos="0 0 0.40">
      <freejoint name="base_free"/>
      <camera name="track" mode="trackcom" pos="0.6 -1.4 0.45"
              xyaxes="0.92 0.39 0 -0.12 0.29 0.95"/>
      <light name="spot" mode="trackcom" pos="0 0 2" dir="0 0 -1" diffuse="0.4 0.4 0.4"/>
      <site name="imu" pos="0 0 0"/>
      <!-- body: 3.3 kg, principal inertia about the base axes -->
      <inertial pos="0 0 0" mass="3.3" diaginertia="0.011253 0.036203 0.042673"/>
      <geom name="base_box" type="box" size="0.19 0.07 0.05" rgba="0.55 0.7 0.95 1"/>

      <!-- front right leg -->
      <body name="FR_hip_link" pos="0.19 -0.049 0">
        <joint name="FR_hip" class="abad"/>
        <inertial pos="0 -0.036 0" mass="0.57" diaginertia="0.0007148275 0.0007955775 0.00068875"/>
        <geom name="FR_hip_geom" type="capsule" size="0.04" fromto="-0.04 -0.02 0 0.02 -0.02 0"
              rgba="0.85 0.2 0.2 1"/>
        <body name="FR_thigh_link" pos="0 -0.062 0">
          <joint name="FR_thigh" class="hip_pitch"/>
          <inertial pos="0 -0.016 -0.11" mass="0.634"
                    diaginertia="0.00261820866667 0.00265482216667 0.000158764166667"/>
          <geom name="FR_thigh_geom" type="capsule" size="0.02" fromto="0 0 0 0 0 -0.209"
                rgba="0.9 0.7 0.1 1"/>
          <body name="FR_calf_link" pos="0 0 -0.209">
            <joint name="FR_calf" class="knee"/>
            <inertial pos="0 0 -0.1045" mass="0.064"
                      diaginertia="0.000214698666667 0.000214698666667 2.73066666667e-06"/>
            <geom name="FR_calf_geom" type="capsule" size="0.01" fromto="0 0 0 0 0 -0.15"
                  rgba="0.2 0.2 0.8 1"/>
            <body name="FR_foot_link" pos="0 0 -0.18">
              <inertial pos="0 0 0" mass="0.15" diaginertia="4.2135e-05 4.2135e-05 4.2135e-05"/>
              <geom name="FR_foot" class="foot"/>
              <site name="FR_foot_site"/>
            </body>
          </body>
        </body>
      </body>

      <!-- front left leg -->
      <body name="FL_hip_link" pos="0.19 0.049 0">
        <joint name="FL_hip" class="abad"/>
        <inertial pos="0 0.036 0" mass="0.57" diaginertia="0.0007148275 0.0007955775 0.00068875"/>
        <geom name="FL_hip_geom" type="capsule" size="0.04" fromto="-0.04 0.02 0 0.02 0.02 0"
              rgba="0.85 0.2 0.2 1"/>
        <body name="FL_thigh_link" pos="0 0.062 0">
          <joint name="FL_thigh" class="hip_pitch"/>
          <inertial pos="0 0.016 -0.11" mass="0.634"
                    diaginertia="0.00261820866667 0.00265482216667 0.000158764166667"/>
          <geom name="FL_thigh_geom" type="capsule" size="0.02" fromto="0 0 0 0 0 -0.209"
                rgba="0.9 0.7 0.1 1"/>
          <body name="FL_calf_link" pos="0 0 -0.209">
            <joint name="FL_calf" class="knee"/>
            <inertial pos="0 0 -0.1045" mass="0.064"
                      diaginertia="0.000214698666667 0.000214698666667 2.73066666667e-06"/>
            <geom name="FL_calf_geom" type="capsule" size="0.01" fromto="0 0 0 0 0 -0.15"
                  rgba="0.2 0.2 0.8 1"/>
            <body name="FL_foot_link" pos="0 0 -0.18">
              <inertial pos="0 0 0" mass="0.15" diaginertia="4.2135e-05 4.2135e-05 4.2135e-05"/>
              <geom name="FL_foot" class="foot"/>
              <site name="FL_foot_site"/>
            </body>
          </body>
        </body>
      </body>

      <!-- rear right leg -->
      <body name="RR_hip_link" pos="-0.19 -0.049 0">
        <joint name="RR_hip" class="abad"/>
        <inertial pos="0 -0.036 0" mass="0.57" diaginertia="0.0007148275 0.0007955775 0.00068875"/>
        <geom name="RR_hip_geom" type="capsule" size="0.04" fromto="0.04 -0.02 0 -0.02 -0.02 0"
              rgba="0.85 0.2 0.2 1"/>
        <body name="RR_thigh_link" pos="0 -0.062 0">
          <joint name="RR_thigh" class="hip_pitch"/>
          <inertial pos="0 -0.016 -0.11" mass="0.634"
                    diaginertia="0.00261820866667 0.00265482216667 0.000158764166667"/>
          <geom name="RR_thigh_geom" type="capsule" size="0.02" fromto="0 0 0 0 0 -0.209"
                rgba="0.9 0.7 0.1 1"/>
          <body name="RR_calf_link" pos="0 0 -0.209">
            <joint name="RR_calf" class="knee"/>
            <inertial pos="0 0 -0.1045" mass="0.064"
                      diaginertia="0.000214698666667 0.000214698666667 2.73066666667e-06"/>
            <geom name="RR_calf_geom" type="capsule" size="0.01" fromto="0 0 0 0 0 -0.15"
                  rgba="0.2 0.2 0.8 1"/>
            <body name="RR_foot_link" pos="0 0 -0.18">
              <inertial pos="0 0 0" mass="0.15" diaginertia="4.2135e-05 4.2135e-05 4.2135e-05"/>
              <geom name="RR_foot" class="foot"/>
              <site name="RR_foot_site"/>
            </body>
          </body>
        </body>
      </body>

      <!-- rear left leg -->
      <body name="RL_hip_link" pos="-0.19 0.049 0">
        <joint name="RL_hip" class="abad"/>
        <inertial pos="0 0.036 0" mass="0.57" diaginertia="0.0007148275 0.0007955775 0.00068875"/>
        <geom name="RL_hip_geom" type="capsule" size="0.04" fromto="0.04 0.02 0 -0.02 0.02 0"
              rgba="0.85 0.2 0.2 1"/>
        <body name="RL_thigh_link" pos="0 0.062 0">
          <joint name="RL_thigh" class="hip_pitch"/>
          <inertial pos="0 0.016 -0.11" mass="0.634"
                    diaginertia="0.00261820866667 0.00265482216667 0.000158764166667"/>
          <geom name="RL_thigh_geom" type="capsule" size="0.02" fromto="0 0 0 0 0 -0.209"
                rgba="0.9 0.7 0.1 1"/>
          <body name="RL_calf_link" pos="0 0 -0.209">
            <joint name="RL_calf" class="knee"/>
            <inertial pos="0 0 -0.1045" mass="0.064"
                      diaginertia="0.000214698666667 0.000214698666667 2.73066666667e-06"/>
            <geom name="RL_calf_geom" type="capsule" size="0.01" fromto="0 0 0 0 0 -0.15"
                  rgba="0.2 0.2 0.8 1"/>
            <body name="RL_foot_link" pos="0 0 -0.18">
              <inertial pos="0 0 0" mass="0.15" diaginertia="4.2135e-05 4.2135e-05 4.2135e-05"/>
              <geom name="RL_foot" class="foot"/>
              <site name="RL_foot_site"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- PD actuators, one per joint, in the YAML joint order (= the action order) -->
  <actuator>
    <position name="FR_hip_pd" joint="FR_hip" class="abad"/>
    <position name="FR_thigh_pd" joint="FR_thigh" class="hip_pitch"/>
    <position name="FR_calf_pd" joint="FR_calf" class="knee"/>
    <position name="FL_hip_pd" joint="FL_hip" class="abad"/>
    <position name="FL_thigh_pd" joint="FL_thigh" class="hip_pitch"/>
    <position name="FL_calf_pd" joint="FL_calf" class="knee"/>
    <position name="RR_hip_pd" joint="RR_hip" class="abad"/>
    <position name="RR_thigh_pd" joint="RR_thigh" class="hip_pitch"/>
    <position name="RR_calf_pd" joint="RR_calf" class="knee"/>
    <position name="RL_hip_pd" joint="RL_hip" class="abad"/>
    <position name="RL_thigh_pd" joint="RL_thigh" class="hip_pitch"/>
    <position name="RL_calf_pd" joint="RL_calf" class="knee"/>
  </actuator>
</mujoco>
