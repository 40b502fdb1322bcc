<!--
  Unitree Laikago, written for sdac_ros from the robot's published numbers.
  Primitive collision shapes only (box body, cylinder hips, capsule links, sphere feet); the
  robot's links never collide with each other, only with the ground (collision classes below).
  Leg order FR, FL, RR, RL; per leg: hip ab/ad (x axis), thigh pitch and knee pitch
  (both about -y, so a positive thigh angle swings the foot forward and a positive knee
  angle folds the shank forward under the thigh). Joint ranges are the mechanical stops;
  the actuator control ranges are the (wider) target ranges of the locomotion task.
  PD control: position actuators (kp = 100, bias -kp) plus joint damping (kd = 5),
  force-limited to +-100 N m; the control is constant over the 10 physics substeps.
  The numbers in this file are mirrored in config/robots/laikago.yaml (checked at load).
-->
<mujoco model="laikago">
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
    <joint type="hinge" armature="0.01" frictionloss="0.02" damping="5"/>
    <!-- robot geoms: collide with the ground only (type 2 never meets affinity 1 of another
         robot geom) -->
    <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001"
          rgba="0.25 0.25 0.25 1"/>
    <site size="0.005" rgba="1 0 0 1" group="4"/>
    <position kp="100" forcerange="-100 100"/>
    <default class="abad">
      <joint axis="1 0 0"/>
      <position ctrlrange="-1.0 1.0"/>
    </default>
    <default class="hip_pitch">
      <joint axis="0 -1 0" range="-3.92699 0.523599"/>
      <position ctrlrange="-3.0 1.5"/>
    </default>
    <default class="knee">
      <joint axis="0 -1 0" range="0.610865 2.77507"/>
      <position ctrlrange="-2.0 2.5"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.027" rgba="0.1 0.1 0.1 1"/>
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

    <body name="base" pos="0 0 0.50">
      <freejoint name="base_free"/>
      <camera name="track" mode="trackcom" pos="0.8 -1.9 0.6"
              xyaxes="0.92 0.39 0 -0.12 0.29 0.95"/>
      <light name="spot" mode="trackcom" pos="0 0 2.5" dir="0 0 -1" diffuse="0.4 0.4 0.4"/>
      <site name="imu" pos="0 0 0"/>
      <!-- trunk: 13.7 kg, CoM slightly above the hip plane -->
      <inertial pos="0.002284 -4.1e-05 0.025165" quat="-0.00605949 0.710803 -0.00734309 0.703327"
                mass="13.733" diaginertia="0.254491 0.250684 0.0733281"/>
      <geom name="base_box" type="box" size="0.2808 0.086 0.09375" pos="0 0 0.01675"
            rgba="0.2 0.2 0.2 1"/>

      <!-- front right leg -->
      <body name="FR_hip_link" pos="0.21935 -0.0875 0">
        <joint name="FR_hip" class="abad" range="-1.0472 0.872665"/>
        <inertial pos="-0.001568 0.008134 0.000864" quat="0.629953 0.350191 0.35823 0.593462"
                  mass="1.096" diaginertia="0.000983491 0.000885646 0.000800926"/>
        <geom name="FR_hip_geom" type="cylinder" size="0.041 0.04" pos="0 0.021 0"
              zaxis="0 1 0" rgba="0.25 0.25 0.25 1"/>
        <body name="FR_thigh_link" pos="0 -0.037 0">
          <joint name="FR_thigh" class="hip_pitch"/>
          <inertial pos="-0.000482 -0.02001 -0.031996"
                    quat="0.999848 0.00577968 -0.0153453 -0.00595156" mass="1.528"
                    diaginertia="0.00992391 0.00928096 0.00177389"/>
          <geom name="FR_thigh_geom" type="capsule" size="0.02" fromto="0 0 -0.01 0 0 -0.24"
                rgba="0.25 0.25 0.25 1"/>
          <body name="FR_calf_link" pos="0 0 -0.25">
            <joint name="FR_calf" class="knee"/>
            <inertial pos="-0.002196 -0.000381 -0.12338"
                      quat="0.712765 0.000467477 -0.000119366 0.701402" mass="0.241"
                      diaginertia="0.00619655 0.00618196 3.47683e-05"/>
            <geom name="FR_calf_geom" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"
                  rgba="0.9 0.9 0.85 1"/>
            <body name="FR_foot_link" pos="0 0 -0.25">
              <inertial pos="0 0 0" mass="0.001" diaginertia="3e-07 3e-07 3e-07"/>
              <geom name="FR_foot" class="foot"/>
              <site name="FR_foot_site"/>
            </body>
          </body>
        </body>
      </body>
      <!-- front left leg -->
      <body name="FL_hip_link" pos="0.21935 0.0875 0">
        <joint name="FL_hip" class="abad" range="-0.872665 1.0472"/>
        <inertial pos="-0.001568 -0.008134 0.000864" quat="0.593462 0.35823 0.350191 0.629953"
                  mass="1.096" diaginertia="0.000983491 0.000885646 0.000800926"/>
        <geom name="FL_hip_geom" type="cylinder" size="0.041 0.04" pos="0 -0.021 0"
              zaxis="0 1 0" rgba="0.25 0.25 0.25 1"/>
        <body name="FL_thigh_link" pos="0 0.037 0">
          <joint name="FL_thigh" class="hip_pitch"/>
          <inertial pos="-0.000482 0.02001 -0.031996"
                    quat="0.999848 -0.00577968 -0.0153453 0.00595156" mass="1.528"
                    diaginertia="0.00992391 0.00928096 0.00177389"/>
          <geom name="FL_thigh_geom" type="capsule" size="0.02" fromto="0 0 -0.01 0 0 -0.24"
                rgba="0.25 0.25 0.25 1"/>
          <body name="FL_calf_link" pos="0 0 -0.25">
            <joint name="FL_calf" class="knee"/>
            <inertial pos="-0.002196 -0.000381 -0.12338"
                      quat="0.712765 0.000467477 -0.000119366 0.701402" mass="0.241"
                      diaginertia="0.00619655 0.00618196 3.47683e-05"/>
            <geom name="FL_calf_geom" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"
                  rgba="0.9 0.9 0.85 1"/>
            <body name="FL_foot_link" pos="0 0 -0.25">
              <inertial pos="0 0 0" mass="0.001" diaginertia="3e-07 3e-07 3e-07"/>
              <geom name="FL_foot" class="foot"/>
              <site name="FL_foot_site"/>
            </body>
          </body>
        </body>
      </body>
      <!-- rear right leg -->
      <body name="RR_hip_link" pos="-0.21935 -0.0875 0">
        <joint name="RR_hip" class="abad" range="-1.0472 0.872665"/>
        <inertial pos="0.001568 0.008134 0.000864" quat="0.35823 0.593462 0.629953 0.350191"
                  mass="1.096" diaginertia="0.000983491 0.000885646 0.000800926"/>
        <geom name="RR_hip_geom" type="cylinder" size="0.041 0.04" pos="0 0.021 0"
              zaxis="0 1 0" rgba="0.25 0.25 0.25 1"/>
        <body name="RR_thigh_link" pos="0 -0.037 0">
          <joint name="RR_thigh" class="hip_pitch"/>
          <inertial pos="-0.000482 -0.02001 -0.031996"
                    quat="0.999848 0.00577968 -0.0153453 -0.00595156" mass="1.528"
                    diaginertia="0.00992391 0.00928096 0.00177389"/>
          <geom name="RR_thigh_geom" type="capsule" size="0.02" fromto="0 0 -0.01 0 0 -0.24"
                rgba="0.25 0.25 0.25 1"/>
          <body name="RR_calf_link" pos="0 0 -0.25">
            <joint name="RR_calf" class="knee"/>
            <inertial pos="-0.002196 -0.000381 -0.12338"
                      quat="0.712765 0.000467477 -0.000119366 0.701402" mass="0.241"
                      diaginertia="0.00619655 0.00618196 3.47683e-05"/>
            <geom name="RR_calf_geom" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"
                  rgba="0.9 0.9 0.85 1"/>
            <body name="RR_foot_link" pos="0 0 -0.25">
              <inertial pos="0 0 0" mass="0.001" diaginertia="3e-07 3e-07 3e-07"/>
              <geom name="RR_foot" class="foot"/>
              <site name="RR_foot_site"/>
            </body>
          </body>
        </body>
      </body>
      <!-- rear left leg -->
      <body name="RL_hip_link" pos="-0.21935 0.0875 0">
        <joint name="RL_hip" class="abad" range="-0.872665 1.0472"/>
        <inertial pos="0.001568 -0.008134 0.000864" quat="0.350191 0.629953 0.593462 0.35823"
                  mass="1.096" diaginertia="0.000983491 0.000885646 0.000800926"/>
        <geom name="RL_hip_geom" type="cylinder" size="0.041 0.04" pos="0 -0.021 0"
              zaxis="0 1 0" rgba="0.25 0.25 0.25 1"/>
        <body name="RL_thigh_link" pos="0 0.037 0">
          <joint name="RL_thigh" class="hip_pitch"/>
          <inertial pos="-0.000482 0.02001 -0.031996"
                    quat="0.999848 -0.00577968 -0.0153453 0.00595156" mass="1.528"
                    diaginertia="0.00992391 0.00928096 0.00177389"/>
          <geom name="RL_thigh_geom" type="capsule" size="0.02" fromto="0 0 -0.01 0 0 -0.24"
                rgba="0.25 0.25 0.25 1"/>
          <body name="RL_calf_link" pos="0 0 -0.25">
            <joint name="RL_calf" class="knee"/>
            <inertial pos="-0.002196 -0.000381 -0.12338"
                      quat="0.712765 0.000467477 -0.000119366 0.701402" mass="0.241"
                      diaginertia="0.00619655 0.00618196 3.47683e-05"/>
            <geom name="RL_calf_geom" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.2"
                  rgba="0.9 0.9 0.85 1"/>
            <body name="RL_foot_link" pos="0 0 -0.25">
              <inertial pos="0 0 0" mass="0.001" diaginertia="3e-07 3e-07 3e-07"/>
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
