<mujoco model="hoap3">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="hoap3">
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
    <material name="white" rgba="0.92 0.92 0.95 1"/>
    <material name="grey" rgba="0.35 0.37 0.4 1"/>
    <material name="blue" rgba="0.2 0.35 0.75 1"/>
    <material name="black" rgba="0.05 0.05 0.05 1"/>
  </asset>

  <worldbody>
    <body name="waist" childclass="hoap3">
      <inertial pos="-0.032271 0.000329 0.316138" mass="0.417" fullinertia="0.000660777 0.000170178 0.000642117 -0.0000049344 0.0000067465 0.0000015178"/>
      <geom class="visual" type="ellipsoid" size="0.055 0.075 0.035" pos="-0.03 0 0.275" material="grey"/>
      <geom class="visual" type="sphere" size="0.03" pos="-0.03 0.045 0.245" material="grey"/>
      <geom class="visual" type="sphere" size="0.03" pos="-0.03 -0.045 0.245" material="grey"/>
      <geom class="visual" type="capsule" size="0.027" fromto="-0.03 0.045 0.24 -0.025 0.045 0.15" material="white"/>
      <geom class="visual" type="capsule" size="0.027" fromto="-0.03 -0.045 0.24 -0.025 -0.045 0.15" material="white"/>
      <geom class="visual" type="sphere" size="0.026" pos="-0.025 0.045 0.145" material="blue"/>
      <geom class="visual" type="sphere" size="0.026" pos="-0.025 -0.045 0.145" material="blue"/>
      <geom class="visual" type="capsule" size="0.024" fromto="-0.025 0.045 0.14 -0.03 0.045 0.05" material="white"/>
      <geom class="visual" type="capsule" size="0.024" fromto="-0.025 -0.045 0.14 -0.03 -0.045 0.05" material="white"/>
      <geom class="visual" type="ellipsoid" size="0.065 0.035 0.018" pos="-0.01 0.045 0.02" material="grey"/>
      <geom class="visual" type="ellipsoid" size="0.065 0.035 0.018" pos="-0.01 -0.045 0.02" material="grey"/>
      <geom name="waist_collision" class="collision" type="box" size="0.05 0.07 0.03" pos="-0.03 0 0.275"/>
      <body name="chest" pos="0 0 0.305">
        <inertial pos="-0.049489 0.000893 0.084174" mass="3.26" fullinertia="0.0121947 0.0175644 0.0156708 0.000295479 0.000684001 0.000145795"/>
        <joint name="torso_pitch" class="torso" axis="0 1 0" range="0 1.553343"/>
        <geom class="visual" type="ellipsoid" size="0.065 0.082 0.09" pos="-0.045 0 0.08" material="white"/>
        <geom class="visual" type="ellipsoid" size="0.02 0.055 0.05" pos="0.005 0 0.085" material="blue"/>
        <geom class="visual" type="ellipsoid" size="0.035 0.065 0.065" pos="-0.105 0 0.08" material="grey"/>
        <geom class="visual" type="capsule" size="0.018" fromto="-0.035 0 0.13 -0.035 0 0.16" material="grey"/>
        <geom name="chest_collision" class="collision" type="box" size="0.06 0.075 0.075" pos="-0.045 0 0.075"/>
        <body name="head_pan_link" pos="-0.035 0 0.125">
          <inertial pos="0.005397 -0.001581 0.056403" mass="0.071" fullinertia="0.0000690569 0.0000641244 0.0000333541 0.0000010855 -0.0000098369 0.0000050894"/>
          <joint name="head_pan" class="rc_servo" axis="0 0 1" range="-1.0297443 1.0297443"/>
          <geom class="visual" type="cylinder" size="0.018 0.045" pos="0.005 0 0.05" material="grey"/>
          <body name="head_tilt_link" pos="0.015 0 0.103">
            <inertial pos="0 0 0" mass="0.005" fullinertia="0.000001 0.000001 0.000001 0 0 0"/>
            <joint name="head_tilt" class="rc_servo" axis="0 -1 0" range="-0.7679449 0.2443461"/>
            <body name="head">
              <inertial pos="-0.00104 0.000018 0.00518" mass="0.412" fullinertia="0.000552356 0.000682132 0.00073214 0.0000031787 -0.0000077732 -0.0000004578"/>
              <joint name="head_roll" class="rc_servo" axis="-1 0 0" range="-0.2443461 0.2443461"/>
              <geom class="visual" type="ellipsoid" size="0.055 0.06 0.055" pos="0.005 0 0.02" material="white"/>
              <geom class="visual" type="ellipsoid" size="0.022 0.045 0.02" pos="0.04 0 0.025" material="black"/>
              <geom class="visual" type="cylinder" size="0.02 0.006" pos="0 0.06 0.02" zaxis="0 1 0" material="blue"/>
              <geom class="visual" type="cylinder" size="0.02 0.006" pos="0 -0.06 0.02" zaxis="0 1 0" material="blue"/>
              <geom name="head_collision" class="collision" type="box" size="0.055 0.065 0.055" pos="0.005 0 0.02"/>
              <site name="head_camera" pos="0.06 0 0.02"/>
            </body>
          </body>
        </body>
        <body name="l_shoulder_pitch_link" pos="-0.035 0.111 0.125">
          <inertial pos="-0.000036 -0.006348 -0.006642" mass="0.21" fullinertia="0.000086676 0.0000729706 0.0000669975 0.0000002137 -0.0000000854 0.0000031487"/>
          <joint name="l_shoulder_pitch" class="dc_servo" axis="0 1 0" range="-1.5707963 2.6179939"/>
          <geom class="visual" type="sphere" size="0.032" pos="0 0.008 0" material="blue"/>
          <body name="l_shoulder_roll_link">
            <inertial pos="0.046362 0.000747 -0.003774" mass="0.234" fullinertia="0.0000955349 0.000190701 0.000167377 0.0000045386 -0.0000108196 0.0000004727"/>
            <joint name="l_shoulder_roll" class="dc_servo" axis="0 0 1" range="0 1.6580628"/>
            <body name="l_upper_arm">
              <inertial pos="0.10891 -0.001602 -0.00271" mass="0.1965" fullinertia="0.0000681049 0.0000530426 0.0000651094 0.0000005663 0.0000016632 -0.0000001249"/>
              <joint name="l_shoulder_yaw" class="dc_servo" axis="1 0 0" range="-1.5707963 1.5707963"/>
              <geom class="visual" type="capsule" size="0.026" fromto="0.02 0 0 0.09 0 0" material="white"/>
              <geom name="l_upper_arm_collision" class="collision" type="capsule" size="0.025"
                fromto="0.02 0 0 0.09 0 0"/>
              <body name="l_forearm" pos="0.111 0 0">
                <inertial pos="0.066477 0.000559 0.000962" mass="0.216" fullinertia="0.000103303 0.000335228 0.00035907 -0.0000222301 -0.000000735 -0.0000007266"/>
                <joint name="l_elbow" class="dc_servo" axis="0 1 0" range="-1.9896753 0"/>
                <geom class="visual" type="sphere" size="0.026" material="grey"/>
                <geom class="visual" type="capsule" size="0.023" fromto="0.01 0 0 0.038 0 0" material="white"/>
                <geom name="l_forearm_collision" class="collision" type="capsule" size="0.022"
                  fromto="0.015 0 0 0.04 0 0"/>
                <body name="l_wrist" pos="0.0478 0 0">
                  <inertial pos="0.04 0 0" mass="0.01" fullinertia="0.0000031633 0.0000088333 0.00000783 0 0 0"/>
                  <joint name="l_wrist_yaw" class="hand_servo" axis="1 0 0" range="-1.553343 1.553343"/>
                  <geom class="visual" type="ellipsoid" size="0.047 0.02 0.027" pos="0.06 0 0" material="blue"/>
                  <geom name="l_hand_collision" class="collision" type="box" size="0.045 0.018 0.025"
                    pos="0.06 0 0"/>
                  <site name="l_hand" pos="0.1232 0 0"/>
                  <body name="l_finger" pos="0.06 0 -0.015">
                    <inertial pos="0.02 0 -0.008" mass="0.005" fullinertia="0.0000002083 0.0000012083 0.0000010833 0 0 0"/>
                    <joint name="l_gripper" class="hand_servo" axis="0 1 0" range="-1.0297443 1.0297443"/>
                    <geom class="visual" type="capsule" size="0.0055" fromto="0 0.008 -0.008 0.045 0.008 -0.008" material="grey"/>
                    <geom class="visual" type="capsule" size="0.0055" fromto="0 -0.008 -0.008 0.045 -0.008 -0.008" material="grey"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
        <body name="r_shoulder_pitch_link" pos="-0.035 -0.111 0.125">
          <inertial pos="0.000083 0.006348 -0.006668" mass="0.21" fullinertia="0.0000866688 0.0000729623 0.0000669963 -0.0000005211 -0.0000000659 -0.0000032496"/>
          <joint name="r_shoulder_pitch" class="dc_servo" axis="0 1 0" range="-1.5707963 2.6179939"/>
          <geom class="visual" type="sphere" size="0.032" pos="0 -0.008 0" material="blue"/>
          <body name="r_shoulder_roll_link">
            <inertial pos="0.046385 -0.000658 -0.003774" mass="0.234" fullinertia="0.0000955647 0.000190208 0.000166913 -0.00000438 -0.000010948 -0.0000001911"/>
            <joint name="r_shoulder_roll" class="dc_servo" axis="0 0 1" range="-1.6580628 0"/>
            <body name="r_upper_arm">
              <inertial pos="0.108795 0.001602 -0.002722" mass="0.1965" fullinertia="0.0000680659 0.0000529142 0.0000649972 -0.000000602 0.0000012129 0.0000001212"/>
              <joint name="r_shoulder_yaw" class="dc_servo" axis="1 0 0" range="-1.5707963 1.5707963"/>
              <geom class="visual" type="capsule" size="0.026" fromto="0.02 0 0 0.09 0 0" material="white"/>
              <geom name="r_upper_arm_collision" class="collision" type="capsule" size="0.025"
                fromto="0.02 0 0 0.09 0 0"/>
              <body name="r_forearm" pos="0.111 0 0">
                <inertial pos="0.066422 -0.000616 0.001002" mass="0.216" fullinertia="0.000103381 0.000336596 0.000360567 0.0000220497 -0.0000004532 0.0000008951"/>
                <joint name="r_elbow" class="dc_servo" axis="0 1 0" range="-1.9896753 0"/>
                <geom class="visual" type="sphere" size="0.026" material="grey"/>
                <geom class="visual" type="capsule" size="0.023" fromto="0.01 0 0 0.038 0 0" material="white"/>
                <geom name="r_forearm_collision" class="collision" type="capsule" size="0.022"
                  fromto="0.015 0 0 0.04 0 0"/>
                <body name="r_wrist" pos="0.0478 0 0">
                  <inertial pos="0.04 0 0" mass="0.01" fullinertia="0.0000031633 0.0000088333 0.00000783 0 0 0"/>
                  <joint name="r_wrist_yaw" class="hand_servo" axis="1 0 0" range="-1.553343 1.553343"/>
                  <geom class="visual" type="ellipsoid" size="0.047 0.02 0.027" pos="0.06 0 0" material="blue"/>
                  <geom name="r_hand_collision" class="collision" type="box" size="0.045 0.018 0.025"
                    pos="0.06 0 0"/>
                  <site name="r_hand" pos="0.1232 0 0"/>
                  <body name="r_finger" pos="0.06 0 -0.015">
                    <inertial pos="0.02 0 -0.008" mass="0.005" fullinertia="0.0000002083 0.0000012083 0.0000010833 0 0 0"/>
                    <joint name="r_gripper" class="hand_servo" axis="0 1 0" range="-1.0297443 1.0297443"/>
                    <geom class="visual" type="capsule" size="0.0055" fromto="0 0.008 -0.008 0.045 0.008 -0.008" material="grey"/>
                    <geom class="visual" type="capsule" size="0.0055" fromto="0 -0.008 -0.008 0.045 -0.008 -0.008" material="grey"/>
                  </body>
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
    <exclude body1="l_forearm" body2="l_wrist"/>
    <exclude body1="r_forearm" body2="r_wrist"/>
  </contact>

  <actuator>
    <position name="torso_pitch" joint="torso_pitch" class="torso"/>
    <position name="head_pan" joint="head_pan" class="rc_servo"/>
    <position name="head_tilt" joint="head_tilt" class="rc_servo"/>
    <position name="head_roll" joint="head_roll" class="rc_servo"/>
    <position name="l_shoulder_pitch" joint="l_shoulder_pitch" class="dc_servo"/>
    <position name="l_shoulder_roll" joint="l_shoulder_roll" class="dc_servo"/>
    <position name="l_shoulder_yaw" joint="l_shoulder_yaw" class="dc_servo"/>
    <position name="l_elbow" joint="l_elbow" class="dc_servo"/>
    <position name="l_wrist_yaw" joint="l_wrist_yaw" class="hand_servo"/>
    <position name="l_gripper" joint="l_gripper" class="hand_servo"/>
    <position name="r_shoulder_pitch" joint="r_shoulder_pitch" class="dc_servo"/>
    <position name="r_shoulder_roll" joint="r_shoulder_roll" class="dc_servo"/>
    <position name="r_shoulder_yaw" joint="r_shoulder_yaw" class="dc_servo"/>
    <position name="r_elbow" joint="r_elbow" class="dc_servo"/>
    <position name="r_wrist_yaw" joint="r_wrist_yaw" class="hand_servo"/>
    <position name="r_gripper" joint="r_gripper" class="hand_servo"/>
  </actuator>

  <custom>
    <numeric name="velocity_limit/torso_pitch" data="4.76"/>
    <numeric name="velocity_limit/head_pan" data="5.2"/>
    <numeric name="velocity_limit/head_tilt" data="5.2"/>
    <numeric name="velocity_limit/head_roll" data="5.2"/>
    <numeric name="velocity_limit/l_shoulder_pitch" data="4.76"/>
    <numeric name="velocity_limit/l_shoulder_roll" data="4.76"/>
    <numeric name="velocity_limit/l_shoulder_yaw" data="4.76"/>
    <numeric name="velocity_limit/l_elbow" data="4.76"/>
    <numeric name="velocity_limit/l_wrist_yaw" data="5.2"/>
    <numeric name="velocity_limit/l_gripper" data="5.2"/>
    <numeric name="velocity_limit/r_shoulder_pitch" data="4.76"/>
    <numeric name="velocity_limit/r_shoulder_roll" data="4.76"/>
    <numeric name="velocity_limit/r_shoulder_yaw" data="4.76"/>
    <numeric name="velocity_limit/r_elbow" data="4.76"/>
    <numeric name="velocity_limit/r_wrist_yaw" data="5.2"/>
    <numeric name="velocity_limit/r_gripper" data="5.2"/>
  </custom>

  <keyframe>
    <key name="home" qpos="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" ctrl="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
    <key name="rest" qpos="0 0 0 0 0.872664626 0.523598776 0.523598776 -1.047197551 -0.523598776 0 0.872664626 -0.523598776 -0.523598776 -1.047197551 -0.523598776 0" ctrl="0 0 0 0 0.872664626 0.523598776 0.523598776 -1.047197551 -0.523598776 0 0.872664626 -0.523598776 -0.523598776 -1.047197551 -0.523598776 0"/>
  </keyframe>
</mujoco>
