<!--
  Cassie (Agility Robotics) biped, written for sdac_ros from the robot's published numbers
  (masses, inertias, link lengths, joint axes and ranges, motor gear ratios and torque limits).
  Primitive shapes only: box soles meet the ground, a capsule pelvis guard catches falls, every
  other shape is visual and never collides; links never collide with each other.

  COUPLED-TARSUS LEG (a variant of cassie.xml; same bodies above the knee, same feet, same
  actuators). The real leg is a closed linkage: a shin on a stiff leaf spring below the knee, a
  passive tarsus joint held by a push rod from the thigh, a heel spring, and a toe motor that
  turns the foot through a crank and a second rod. Here the push-rod four-bar is one joint
  equality: the passive tarsus hinge follows the knee,
      tarsus = -1.18740 - 0.98975 * knee   (rad; 0 at the standing knee -1.1997),
  the straight-line fit of the four-bar's closure over the knee range (within 0.0024 rad),
  so the tarsus keeps its orientation relative to the thigh as on the robot, and the rod's
  force reaches the knee through the equality's multiplier (an ideal massless linkage).
  The shin group (knee housing, knee spring, shin; springs undeflected) is one body turned by
  the knee motor; the tarsus group (tarsus, heel spring, toe crank and toe rod) is one body on
  the tarsus hinge; the toe motor turns the foot directly (a hinge at the tarsus tip). Every
  mass is kept (33.312 kg in total); each group's inertia is lumped about its centre of mass.
  In the standing pose the geometry is that of cassie.xml; away from it the tarsus no longer
  turns with the knee. The tarsus is not actuated and not in the action or observation:
  sim_bridge.couplings.JointCouplings reads the equality and sets the tarsus from the knee
  wherever a pose is written (reset, reference IK, the CoM of a ROS state).

  Joint angles keep the robot's conventions (same zeros and signs); the right hip roll and hip
  yaw axes are mirrored so that both legs share one range table, per leg
  [hip roll, hip yaw, hip pitch, knee, toe]: positive hip roll spreads the leg outwards,
  positive hip yaw turns the toes outwards, positive hip pitch swings the leg forwards, knee
  and toe angles are negative. Every body frame is parallel to the pelvis frame when all joint
  angles are zero.

  PD control at the joints: position actuators (gain kp, bias -kp, velocity gain kv) with the
  force clamped to the motor limit, constant over the physics substeps. The robot's motor
  PD gains Kp = [100, 100, 88, 96, 50], Kd = [10, 10, 8, 9.6, 5] (per leg) act on motor
  torque, and the gearboxes (25, 25, 16, 16, 50) multiply both the PD output and its limit
  (4.5, 4.5, 12.2, 12.2, 0.9 N m): at the joint kp = gear Kp, kv = gear Kd and the torque
  limit = gear x motor limit. The numbers in this file are mirrored in
  config/robots/cassie.yaml, which config/robots/cassie_coupled.yaml inherits (checked at
  load).
-->
<mujoco model="cassie_coupled">
  <compiler angle="radian" autolimits="true"/>
  <!-- 2 ms physics; Newton solver, elliptic friction cones; implicitfast integrates the
       stiff actuator damping (kv) implicitly. impratio stays 1: with these stiff joints a
       raised impratio (5) makes the stance feet rock and throws the robot at 2 ms -->
  <option timestep="0.002" solver="Newton" cone="elliptic" impratio="1"
          integrator="implicitfast"/>

  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>

  <default>
    <joint type="hinge"/>
    <!-- collision geoms: meet the ground only (type 2 never meets affinity 1 of a robot geom);
         stiff contacts (time constant 5 ms): with the default 20 ms the stiff joints and the
         soft ground rock the standing robot in a 2 Hz limit cycle at this timestep -->
    <geom contype="2" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" solref="0.005 1"
          rgba="0.2 0.2 0.25 1"/>
    <site size="0.01" rgba="1 0 0 1" group="4"/>
    <!-- per joint: range = actuator ctrlrange (rad), rotor armature (kg m^2); position
         actuator kp (N m/rad), kv (N m s/rad), force limit (N m), all at the joint -->
    <default class="hip_roll">
      <joint axis="1 0 0" range="-0.261799 0.392699" armature="0.038125"/>
      <position kp="2500" kv="250" ctrlrange="-0.261799 0.392699" forcerange="-112.5 112.5"/>
    </default>
    <default class="hip_yaw">
      <joint axis="0 0 1" range="-0.392699 0.392699" armature="0.038125"/>
      <position kp="2500" kv="250" ctrlrange="-0.392699 0.392699" forcerange="-112.5 112.5"/>
    </default>
    <default class="hip_pitch">
      <joint axis="0 -1 0" range="-0.872665 1.396263" armature="0.09344"/>
      <position kp="1408" kv="128" ctrlrange="-0.872665 1.396263" forcerange="-195.2 195.2"/>
    </default>
    <default class="knee">
      <joint axis="0 -1 0" range="-2.862340 -0.645772" armature="0.09344"/>
      <position kp="1536" kv="153.6" ctrlrange="-2.862340 -0.645772"
                forcerange="-195.2 195.2"/>
    </default>
    <default class="toe">
      <joint axis="0 -1 0" range="-2.443461 -0.523599" armature="0.01225"/>
      <position kp="2500" kv="250" ctrlrange="-2.443461 -0.523599" forcerange="-45 45"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" rgba="0.85 0.55 0.15 1"/>
    </default>
    <default class="sole">
      <geom type="box" rgba="0.1 0.1 0.1 1"/>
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
          contype="1" conaffinity="2" condim="3" friction="1.0 0.005 0.0001" solref="0.005 1"/>

    <body name="pelvis" pos="0 0 1.01">
      <freejoint name="pelvis_free"/>
      <camera name="track" mode="trackcom" pos="0.9 -2.6 0.3"
              xyaxes="0.95 0.31 0 -0.05 0.16 0.99"/>
      <light name="spot" mode="trackcom" pos="0 0 2.5" dir="0 0 -1" diffuse="0.4 0.4 0.4"/>
      <site name="imu" pos="0.03155 0 -0.07996"/>
      <!-- pelvis: 10.33 kg; inertia about the pelvis axes at its centre of mass -->
      <inertial pos="0.05066 0.00035 0.02841" mass="10.33"
                fullinertia="0.085821 0.049222 0.08626 1.276e-05 -0.0001602 -0.000414"/>
      <geom name="pelvis_guard" type="capsule" size="0.11"
            fromto="0.03 -0.07 0.01 0.03 0.07 0.01"/>
      <geom class="visual" type="box" size="0.1 0.09 0.07" pos="0.03 0 0.02"/>

      <!-- left leg -->
      <body name="left_hip_roll_link" pos="0.021 0.135 0">
        <joint name="left_hip_roll" class="hip_roll" axis="1 0 0"/>
        <inertial pos="-0.04428 0 0.01793" mass="1.82"
          fullinertia="0.002135 0.003793 0.003431 3.99e-06 0.00084 6.65e-07"/>
        <geom class="visual" type="capsule" size="0.045" fromto="0.03 0 0 -0.07 0 0"/>
        <body name="left_hip_yaw_link" pos="-0.07 0 0">
          <joint name="left_hip_yaw" class="hip_yaw" axis="0 0 1"/>
          <inertial pos="0 -0.00001 -0.03428" mass="1.171"
            fullinertia="0.002443 0.002803 0.000842 -4e-08 2.462e-07 -2.71e-08"/>
          <geom class="visual" type="capsule" size="0.04" fromto="0 0 0 0 0 -0.09"/>
          <body name="left_thigh" pos="0 0 -0.09">
            <joint name="left_hip_pitch" class="hip_pitch"/>
            <inertial pos="-0.00591 0.03407 -0.06111" mass="5.6767"
              fullinertia="0.031929 0.042367 0.022051 -0.001799 -0.003583 -0.000474"/>
            <geom class="visual" type="capsule" size="0.06" fromto="0 0 0 0 -0.0045 -0.12"/>
            <body name="left_shin" pos="0 -0.0045 -0.12">
              <joint name="left_knee" class="knee"/>
              <inertial pos="0.04491 0.00101 -0.1217" mass="1.5208"
                fullinertia="0.0322916 0.0337974 0.0022335 7.55e-05 0.0019916 -0.0001963"/>
              <geom class="visual" type="capsule" size="0.035"
                    fromto="0 0 0 0.06741 0 -0.49544"/>
              <body name="left_tarsus" pos="0.06741 0 -0.49544">
                <joint name="left_tarsus" axis="0 -1 0" damping="0.1"/>
                <inertial pos="0.09689 -0.0033 -0.04283" mass="1.1527"
                  fullinertia="0.0015381 0.0248337 0.023816 0.0001759 0.004604 -3e-05"/>
                <geom class="visual" type="capsule" size="0.03"
                      fromto="0 0 0 0.39748 0 -0.10038"/>
                <body name="left_foot_link" pos="0.39748 0 -0.10038">
                  <joint name="left_toe" class="toe"/>
                  <inertial pos="0.00878 0.00014 0.02647" mass="0.1498"
                    fullinertia="0.00020858 0.00033261 0.00013323 -1.285e-06 0.000112 5.983e-07"/>
                  <geom name="left_foot" class="sole" size="0.1 0.035 0.01" pos="0.02201 0 0.04609"
                        xyaxes="-0.66165 0 0.74981 0 1 0"/>
                  <site name="left_foot_site" pos="0.02951 0 0.05271"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right leg -->
      <body name="right_hip_roll_link" pos="0.021 -0.135 0">
        <joint name="right_hip_roll" class="hip_roll" axis="-1 0 0"/>
        <inertial pos="-0.04428 0 0.01793" mass="1.82"
          fullinertia="0.002135 0.003793 0.003431 -3.99e-06 0.00084 -6.65e-07"/>
        <geom class="visual" type="capsule" size="0.045" fromto="0.03 0 0 -0.07 0 0"/>
        <body name="right_hip_yaw_link" pos="-0.07 0 0">
          <joint name="right_hip_yaw" class="hip_yaw" axis="0 0 -1"/>
          <inertial pos="0 0.00001 -0.03428" mass="1.171"
            fullinertia="0.002443 0.002803 0.000842 4e-08 2.462e-07 2.71e-08"/>
          <geom class="visual" type="capsule" size="0.04" fromto="0 0 0 0 0 -0.09"/>
          <body name="right_thigh" pos="0 0 -0.09">
            <joint name="right_hip_pitch" class="hip_pitch"/>
            <inertial pos="-0.00591 -0.03407 -0.06111" mass="5.6767"
              fullinertia="0.031929 0.042367 0.022051 0.001799 -0.003583 0.000474"/>
            <geom class="visual" type="capsule" size="0.06" fromto="0 0 0 0 0.0045 -0.12"/>
            <body name="right_shin" pos="0 0.0045 -0.12">
              <joint name="right_knee" class="knee"/>
              <inertial pos="0.04491 -0.00101 -0.1217" mass="1.5208"
                fullinertia="0.0322916 0.0337974 0.0022335 -7.55e-05 0.0019916 0.0001963"/>
              <geom class="visual" type="capsule" size="0.035"
                    fromto="0 0 0 0.06741 0 -0.49544"/>
              <body name="right_tarsus" pos="0.06741 0 -0.49544">
                <joint name="right_tarsus" axis="0 -1 0" damping="0.1"/>
                <inertial pos="0.09689 0.0033 -0.04283" mass="1.1527"
                  fullinertia="0.0015381 0.0248337 0.023816 -0.0001759 0.004604 3e-05"/>
                <geom class="visual" type="capsule" size="0.03"
                      fromto="0 0 0 0.39748 0 -0.10038"/>
                <body name="right_foot_link" pos="0.39748 0 -0.10038">
                  <joint name="right_toe" class="toe"/>
                  <inertial pos="0.00878 -0.00014 0.02647" mass="0.1498"
                    fullinertia="0.00020858 0.00033261 0.00013323 1.285e-06 0.000112 -5.983e-07"/>
                  <geom name="right_foot" class="sole" size="0.1 0.035 0.01" pos="0.02201 0 0.04609"
                        xyaxes="-0.66165 0 0.74981 0 1 0"/>
                  <site name="right_foot_site" pos="0.02951 0 0.05271"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- the push-rod four-bar: tarsus = a0 + a1 knee (see the header) -->
  <equality>
    <joint name="left_tarsus_linkage" joint1="left_tarsus" joint2="left_knee"
           polycoef="-1.18740 -0.98975 0 0 0" solref="0.005 1"/>
    <joint name="right_tarsus_linkage" joint1="right_tarsus" joint2="right_knee"
           polycoef="-1.18740 -0.98975 0 0 0" solref="0.005 1"/>
  </equality>

  <!-- PD actuators, one per joint, in the YAML joint order (= the action order) -->
  <actuator>
    <position name="left_hip_roll_pd" joint="left_hip_roll" class="hip_roll"/>
    <position name="left_hip_yaw_pd" joint="left_hip_yaw" class="hip_yaw"/>
    <position name="left_hip_pitch_pd" joint="left_hip_pitch" class="hip_pitch"/>
    <position name="left_knee_pd" joint="left_knee" class="knee"/>
    <position name="left_toe_pd" joint="left_toe" class="toe"/>
    <position name="right_hip_roll_pd" joint="right_hip_roll" class="hip_roll"/>
    <position name="right_hip_yaw_pd" joint="right_hip_yaw" class="hip_yaw"/>
    <position name="right_hip_pitch_pd" joint="right_hip_pitch" class="hip_pitch"/>
    <position name="right_knee_pd" joint="right_knee" class="knee"/>
    <position name="right_toe_pd" joint="right_toe" class="toe"/>
  </actuator>
</mujoco>
