<mujoco model="hoap2">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="hoap2">
      <joint damping="0.02"/>
      <site size="0.006" rgba="1 0.2 0.2 1" group="4"/>
      <default class="dc_servo">
        <joint armature="0.01" actuatorfrcrange="-3 3"/>
        <position kp="30" kv="0.6" inheritrange="1"/>
        <default class="torso">
          <joint armature="0.02" actuatorfrcrange="-4.5 4.5"/>
          <position kp="60" kv="2"/>
        </default>
      </default>
      <default class="rc_servo">
        <joint armature="0.002" actuatorfrcrange="-1.12 1.12"/>
        <position kp="4" kv="0.1" inheritrange="1"/>
      </default>
      <default class="hand_servo">
        <joint armature="0.001" actuatorfrcrange="-0.36 0.36"/>
        <position kp="1" kv="0.03" inheritrange="1"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom group="3" density="0" rgba="0.8 0.3 0.3 0.4"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="silver" rgba="0.75 0.76 0.8 1"/>
    <material name="grey" rgba="0.3 0.32 0.35 1"/>
    <material name="blue" rgba="0.15 0.3 0.7 1"/>
    <material name="black" rgba="0.05 0.05 0.05 1"/>
  </asset>

  <worldbody>
    <body name="waist" childclass="hoap2">
      <inertial pos="-0.02 0 0.224" mass="0.498" fullinertia="0.000747 0.000415 0.0008632 0 0 0"/>
      <geom class="visual" type="ellipsoid" size="0.045 0.065 0.032" pos="-0.02 0 0.224" material="grey"/>
      <geom class="visual" type="capsule" size="0.024" fromto="-0.02 0.038 0.2 -0.015 0.038 0.125" material="silver"/>
      <geom class="visual" type="capsule" size="0.024" fromto="-0.02 -0.038 0.2 -0.015 -0.038 0.125" material="silver"/>
      <geom class="visual" type="sphere" size="0.022" pos="-0.015 0.038 0.12" material="blue"/>
      <geom class="visual" type="sphere" size="0.022" pos="-0.015 -0.038 0.12" material="blue"/>
      <geom class="visual" type="capsule" size="0.021" fromto="-0.015 0.038 0.115 -0.02 0.038 0.04" material="silver"/>
      <geom class="visual" type="capsule" size="0.021" fromto="-0.015 -0.038 0.115 -0.02 -0.038 0.04" material="silver"/>
      <geom class="visual" type="ellipsoid" size="0.055 0.03 0.016" pos="-0.005 0.038 0.018" material="blue"/>
      <geom class="visual" type="ellipsoid" size="0.055 0.03 0.016" pos="-0.005 -0.038 0.018" material="blue"/>
      <geom name="waist_collision" class="collision" type="box" size="0.04 0.06 0.03" pos="-0.02 0 0.224"/>
      <body name="chest" pos="0 0 0.254">
        <inertial pos="-0.04 0 0.06" mass="2.376" fullinertia="0.0061974 0.005247 0.005742 0 0 0"/>
        <joint name="torso_pitch" class="torso" axis="0 1 0" range="0 1.553343"/>
        <geom class="visual" type="ellipsoid" size="0.055 0.072 0.07" pos="-0.04 0 0.06" material="silver"/>
        <geom class="visual" type="ellipsoid" size="0.018 0.05 0.045" pos="0.005 0 0.065" material="blue"/>
        <geom class="visual" type="ellipsoid" size="0.03 0.055 0.05" pos="-0.095 0 0.065" material="blue"/>
        <geom class="visual" type="capsule" size="0.015" fromto="-0.034 0 0.1 -0.034 0 0.13" material="grey"/>
        <geom name="chest_collision" class="collision" type="box" size="0.05 0.065 0.06" pos="-0.04 0 0.06"/>
        <body name="head_pan_link" pos="-0.034 0 0.09">
          <inertial pos="0.005 0 0.05" mass="0.021" fullinertia="0.000012775 0.000012775 0.00000315 0 0 0"/>
          <joint name="head_pan" class="rc_servo" axis="0 0 1" range="-1.0297443 1.0297443"/>
          <geom class="visual" type="cylinder" size="0.015 0.045" pos="0.005 0 0.05" material="grey"/>
          <body name="head" pos="0.015 0 0.103">
            <inertial pos="0 0 0.015" mass="0.067" fullinertia="0.0000809583 0.0000714667 0.0000809583 0 0 0"/>
            <joint name="head_tilt" class="rc_servo" axis="0 -1 0" range="-0.7679449 0.2443461"/>
            <geom class="visual" type="ellipsoid" size="0.045 0.048 0.045" pos="0.005 0 0.015" material="silver"/>
            <geom class="visual" type="ellipsoid" size="0.018 0.035 0.016" pos="0.034 0 0.02" material="black"/>
            <geom name="head_collision" class="collision" type="box" size="0.04 0.045 0.04" pos="0.005 0 0.015"/>
            <site name="head_camera" pos="0.045 0 0.015"/>
          </body>
        </body>
        <body name="l_shoulder_pitch_link" pos="-0.034 0.0995 0.09">
          <inertial pos="0 0.01 0" mass="0.199" fullinertia="0.0000530667 0.0000530667 0.0000530667 0 0 0"/>
          <joint name="l_shoulder_pitch" class="dc_servo" axis="0 1 0" range="-1.5707963 2.6179939"/>
          <geom class="visual" type="sphere" size="0.028" pos="0 0.006 0" material="blue"/>
          <body name="l_shoulder_roll_link">
            <inertial pos="0.02 0 0" mass="0.201" fullinertia="0.0000536 0.000068675 0.000068675 0 0 0"/>
            <joint name="l_shoulder_roll" class="dc_servo" axis="0 0 1" range="0 1.6580628"/>
            <body name="l_upper_arm">
              <inertial pos="0.06 0 0" mass="0.218" fullinertia="0.0000658542 0.0001530542 0.0001453333 0 0 0"/>
              <joint name="l_shoulder_yaw" class="dc_servo" axis="1 0 0" range="-1.5707963 1.5707963"/>
              <geom class="visual" type="capsule" size="0.022" fromto="0.02 0 0 0.08 0 0" material="silver"/>
              <geom name="l_upper_arm_collision" class="collision" type="capsule" size="0.022"
                fromto="0.02 0 0 0.08 0 0"/>
              <body name="l_forearm" pos="0.101 0 0">
                <inertial pos="0.05 0 0" mass="0.168" fullinertia="0.00003955 0.0001358 0.00013055 0 0 0"/>
                <joint name="l_elbow" class="dc_servo" axis="0 1 0" range="-1.9896753 0"/>
                <geom class="visual" type="sphere" size="0.023" material="grey"/>
                <geom class="visual" type="capsule" size="0.019" fromto="0.01 0 0 0.08 0 0" material="silver"/>
                <geom name="l_forearm_collision" class="collision" type="capsule" size="0.019"
                  fromto="0.015 0 0 0.085 0 0"/>
                <body name="l_hand_link" pos="0.1 0 0">
                  <inertial pos="0.02 0 0" mass="0.047" fullinertia="0.0000078333 0.0000160583 0.0000113583 0 0 0"/>
                  <joint name="l_gripper" class="hand_servo" axis="1 0 0" range="-1.0297443 1.0297443"/>
                  <geom class="visual" type="ellipsoid" size="0.024 0.014 0.021" pos="0.012 0 0" material="blue"/>
                  <geom class="visual" type="capsule" size="0.0045" fromto="0.028 0 -0.008 0.046 0 -0.012" material="grey"/>
                  <geom class="visual" type="capsule" size="0.0045" fromto="0.028 0 0.006 0.046 0 0.004" material="grey"/>
                  <geom class="visual" type="capsule" size="0.0045" fromto="0.02 0 0.016 0.034 0 0.024" material="grey"/>
                  <geom name="l_hand_collision" class="collision" type="box" size="0.022 0.012 0.02" pos="0.015 0 0"/>
                  <site name="l_hand" pos="0.03 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
        <body name="r_shoulder_pitch_link" pos="-0.034 -0.0995 0.09">
          <inertial pos="0 -0.01 0" mass="0.199" fullinertia="0.0000530667 0.0000530667 0.0000530667 0 0 0"/>
          <joint name="r_shoulder_pitch" class="dc_servo" axis="0 1 0" range="-1.5707963 2.6179939"/>
          <geom class="visual" type="sphere" size="0.028" pos="0 -0.006 0" material="blue"/>
          <body name="r_shoulder_roll_link">
            <inertial pos="0.02 0 0" mass="0.201" fullinertia="0.0000536 0.000068675 0.000068675 0 0 0"/>
            <joint name="r_shoulder_roll" class="dc_servo" axis="0 0 1" range="-1.6580628 0"/>
            <body name="r_upper_arm">
              <inertial pos="0.06 0 0" mass="0.218" fullinertia="0.0000658542 0.0001530542 0.0001453333 0 0 0"/>
              <joint name="r_shoulder_yaw" class="dc_servo" axis="1 0 0" range="-1.5707963 1.5707963"/>
              <geom class="visual" type="capsule" size="0.022" fromto="0.02 0 0 0.08 0 0" material="silver"/>
              <geom name="r_upper_arm_collision" class="collision" type="capsule" size="0.022"
                fromto="0.02 0 0 0.08 0 0"/>
              <body name="r_forearm" pos="0.101 0 0">
                <inertial pos="0.05 0 0" mass="0.168" fullinertia="0.00003955 0.0001358 0.00013055 0 0 0"/>
                <joint name="r_elbow" class="dc_servo" axis="0 1 0" range="-1.9896753 0"/>
                <geom class="visual" type="sphere" size="0.023" material="grey"/>
                <geom class="visual" type="capsule" size="0.019" fromto="0.01 0 0 0.08 0 0" material="silver"/>
                <geom name="r_forearm_collision" class="collision" type="capsule" size="0.019"
                  fromto="0.015 0 0 0.085 0 0"/>
                <body name="r_hand_link" pos="0.1 0 0">
                  <inertial pos="0.02 0 0" mass="0.047" fullinertia="0.0000078333 0.0000160583 0.0000113583 0 0 0"/>
                  <joint name="r_gripper" class="hand_servo" axis="1 0 0" range="-1.0297443 1.0297443"/>
                  <geom class="visual" type="ellipsoid" size="0.024 0.014 0.021" pos="0.012 0 0" material="blue"/>
                  <geom class="visual" type="capsule" size="0.0045" fromto="0.028 0 -0.008 0.046 0 -0.012" material="grey"/>
                  <geom class="visual" type="capsule" size="0.0045" fromto="0.028 0 0.006 0.046 0 0.004" material="grey"/>
                  <geom class="visual" type="capsule" size="0.0045" fromto="0.02 0 0.016 0.034 0 0.024" material="grey"/>
                  <geom name="r_hand_collision" class="collision" type="box" size="0.022 0.012 0.02" pos="0.015 0 0"/>
                  <site name="r_hand" pos="0.03 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="waist" body2="chest"/>
    <exclude body1="chest" body2="head"/>
    <exclude body1="chest" body2="l_upper_arm"/>
    <exclude body1="chest" body2="r_upper_arm"/>
    <exclude body1="l_upper_arm" body2="l_forearm"/>
    <exclude body1="r_upper_arm" body2="r_forearm"/>
    <exclude body1="l_forearm" body2="l_hand_link"/>
    <exclude body1="r_forearm" body2="r_hand_link"/>
  </contact>

  <actuator>
    <position name="torso_pitch" joint="torso_pitch" class="torso"/>
    <position name="head_pan" joint="head_pan" class="rc_servo"/>
    <position name="head_tilt" joint="head_tilt" class="rc_servo"/>
    <position name="l_shoulder_pitch" joint="l_shoulder_pitch" class="dc_servo"/>
    <position name="l_shoulder_roll" joint="l_shoulder_roll" class="dc_servo"/>
    <position name="l_shoulder_yaw" joint="l_shoulder_yaw" class="dc_servo"/>
    <position name="l_elbow" joint="l_elbow" class="dc_servo"/>
    <position name="l_gripper" joint="l_gripper" class="hand_servo"/>
    <position name="r_shoulder_pitch" joint="r_shoulder_pitch" class="dc_servo"/>
    <position name="r_shoulder_roll" joint="r_shoulder_roll" class="dc_servo"/>
    <position name="r_shoulder_yaw" joint="r_shoulder_yaw" class="dc_servo"/>
    <position name="r_elbow" joint="r_elbow" class="dc_servo"/>
    <position name="r_gripper" joint="r_gripper" class="hand_servo"/>
  </actuator>

  <custom>
    <numeric name="velocity_limit/torso_pitch" data="4.76"/>
    <numeric name="velocity_limit/head_pan" data="5.2"/>
    <numeric name="velocity_limit/head_tilt" data="5.2"/>
    <numeric name="velocity_limit/l_shoulder_pitch" data="4.76"/>
    <numeric name="velocity_limit/l_shoulder_roll" data="4.76"/>
    <numeric name="velocity_limit/l_shoulder_yaw" data="4.76"/>
    <numeric name="velocity_limit/l_elbow" data="4.76"/>
    <numeric name="velocity_limit/l_gripper" data="5.2"/>
    <numeric name="velocity_limit/r_shoulder_pitch" data="4.76"/>
    <numeric name="velocity_limit/r_shoulder_roll" data="4.76"/>
    <numeric name="velocity_limit/r_shoulder_yaw" data="4.76"/>
    <numeric name="velocity_limit/r_elbow" data="4.76"/>
    <numeric name="velocity_limit/r_gripper" data="5.2"/>
  </custom>

  <keyframe>
    <key name="home" qpos="0 0 0 0 0 0 0 0 0 0 0 0 0" ctrl="0 0 0 0 0 0 0 0 0 0 0 0 0"/>
    <key name="rest" qpos="0 0 0 0.872664626 0.523598776 0.523598776 -1.047197551 0 0.872664626 -0.523598776 -0.523598776 -1.047197551 0" ctrl="0 0 0 0.872664626 0.523598776 0.523598776 -1.047197551 0 0.872664626 -0.523598776 -0.523598776 -1.047197551 0"/>
  </keyframe>
</mujoco>
