<mujoco model="robota2">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="robota2">
      <joint damping="0.02"/>
      <site size="0.006" rgba="1 0.2 0.2 1" group="4"/>
      <default class="spine">
        <joint armature="0.02" actuatorfrcrange="-2 2"/>
        <position kp="40" kv="2" inheritrange="1"/>
      </default>
      <default class="neck">
        <joint armature="0.002" actuatorfrcrange="-0.5 0.5"/>
        <position kp="3" kv="0.1" inheritrange="1"/>
      </default>
      <default class="eye">
        <joint armature="0.0002" actuatorfrcrange="-0.05 0.05"/>
        <position kp="0.3" kv="0.008" inheritrange="1"/>
      </default>
      <default class="shoulder">
        <joint armature="0.01" actuatorfrcrange="-1.5 1.5"/>
        <position kp="15" kv="0.5" inheritrange="1"/>
      </default>
      <default class="elbow">
        <joint armature="0.005" actuatorfrcrange="-0.5 0.5"/>
        <position kp="8" kv="0.25" inheritrange="1"/>
      </default>
      <default class="wrist">
        <joint armature="0.001" actuatorfrcrange="-0.2 0.2"/>
        <position kp="1" kv="0.03" inheritrange="1"/>
      </default>
      <default class="gripper">
        <joint armature="0.001" actuatorfrcrange="-0.2 0.2"/>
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
    <material name="skin" rgba="0.96 0.8 0.69 1"/>
    <material name="shirt" rgba="0.85 0.25 0.25 1"/>
    <material name="hair" rgba="0.35 0.22 0.1 1"/>
    <material name="black" rgba="0.05 0.05 0.05 1"/>
    <material name="trousers" rgba="0.2 0.3 0.6 1"/>
    <material name="shoe" rgba="0.95 0.95 0.95 1"/>
    <material name="mouth" rgba="0.75 0.3 0.3 1"/>
  </asset>

  <worldbody>
    <body name="pelvis" childclass="robota2">
      <inertial pos="-0.01 0 0.26" mass="0.8" fullinertia="0.0017333333 0.0010933333 0.0019733333 0 0 0"/>
      <geom class="visual" type="ellipsoid" size="0.05 0.065 0.045" pos="-0.01 0 0.26" material="trousers"/>
      <geom class="visual" type="capsule" size="0.028" fromto="-0.01 0.033 0.24 -0.005 0.033 0.14" material="trousers"/>
      <geom class="visual" type="capsule" size="0.028" fromto="-0.01 -0.033 0.24 -0.005 -0.033 0.14" material="trousers"/>
      <geom class="visual" type="capsule" size="0.022" fromto="-0.005 0.033 0.14 -0.01 0.033 0.045" material="skin"/>
      <geom class="visual" type="capsule" size="0.022" fromto="-0.005 -0.033 0.14 -0.01 -0.033 0.045" material="skin"/>
      <geom class="visual" type="ellipsoid" size="0.045 0.026 0.02" pos="0.005 0.033 0.022" material="shoe"/>
      <geom class="visual" type="ellipsoid" size="0.045 0.026 0.02" pos="0.005 -0.033 0.022" material="shoe"/>
      <geom name="pelvis_collision" class="collision" type="box" size="0.05 0.05 0.04"
        pos="-0.01 0 0.26"/>
      <body name="spine_pitch_link" pos="0 0 0.3">
        <inertial pos="0 0 0" mass="0.05" fullinertia="0.00001 0.00001 0.00001 0 0 0"/>
        <joint name="spine_pitch" class="spine" axis="0 1 0" range="-0.2617994 0.5235988"/>
        <body name="spine_roll_link">
          <inertial pos="0 0 0" mass="0.05" fullinertia="0.00001 0.00001 0.00001 0 0 0"/>
          <joint name="spine_roll" class="spine" axis="1 0 0" range="-0.3490659 0.3490659"/>
          <body name="chest">
            <inertial pos="-0.01 0 0.08" mass="1.2" fullinertia="0.00452 0.00356 0.00296 0 0 0"/>
            <joint name="spine_yaw" class="spine" axis="0 0 1" range="-0.5235988 0.5235988"/>
            <geom class="visual" type="ellipsoid" size="0.052 0.07 0.088" pos="-0.01 0 0.075" material="shirt"/>
            <geom name="chest_collision" class="collision" type="box" size="0.05 0.06 0.08" pos="-0.01 0 0.08"/>
            <body name="neck_yaw_link" pos="0 0 0.17">
              <inertial pos="0 0 0" mass="0.03" fullinertia="0.000006 0.000006 0.000006 0 0 0"/>
              <joint name="neck_yaw" class="neck" axis="0 0 1" range="-1.5707963 1.5707963"/>
              <geom class="visual" type="capsule" size="0.016" fromto="0 0 -0.012 0 0 0.005" material="skin"/>
              <body name="neck_pitch_link">
                <inertial pos="0 0 0" mass="0.03" fullinertia="0.000006 0.000006 0.000006 0 0 0"/>
                <joint name="neck_pitch" class="neck" axis="0 1 0" range="-0.5235988 0.5235988"/>
                <body name="head">
                  <inertial pos="0 0 0.055" mass="0.35" fullinertia="0.0006445833 0.0006445833 0.0005833333 0 0 0"/>
                  <joint name="neck_roll" class="neck" axis="1 0 0" range="-0.5235988 0.5235988"/>
                  <geom class="visual" type="sphere" size="0.055" pos="0 0 0.06" material="skin"/>
                  <geom class="visual" type="sphere" size="0.057" pos="-0.014 0 0.072" material="hair"/>
                  <geom class="visual" type="sphere" size="0.008" pos="0.055 0 0.05" material="skin"/>
                  <geom class="visual" type="ellipsoid" size="0.004 0.014 0.004" pos="0.05 0 0.03" material="mouth"/>
                  <geom class="visual" type="sphere" size="0.012" pos="0 0.055 0.055" material="skin"/>
                  <geom class="visual" type="sphere" size="0.012" pos="0 -0.055 0.055" material="skin"/>
                  <geom name="head_collision" class="collision" type="sphere" size="0.057" pos="0 0 0.06"/>
                  <body name="eyes_tilt_link" pos="0.04 0 0.065">
                    <inertial pos="0 0 0" mass="0.01" fullinertia="0.000002 0.000002 0.000002 0 0 0"/>
                    <joint name="eyes_tilt" class="eye" axis="0 -1 0" range="-0.5235988 0.5235988"/>
                    <body name="l_eye" pos="0.01 0.02 0">
                      <inertial pos="0 0 0" mass="0.005" fullinertia="0.000001 0.000001 0.000001 0 0 0"/>
                      <joint name="l_eye_pan" class="eye" axis="0 0 1" range="-0.6981317 0.6981317"/>
                      <geom class="visual" type="sphere" size="0.011" material="black"/>
                      <site name="l_eye_camera" pos="0.011 0 0"/>
                    </body>
                    <body name="r_eye" pos="0.01 -0.02 0">
                      <inertial pos="0 0 0" mass="0.005" fullinertia="0.000001 0.000001 0.000001 0 0 0"/>
                      <joint name="r_eye_pan" class="eye" axis="0 0 1" range="-0.6981317 0.6981317"/>
                      <geom class="visual" type="sphere" size="0.011" material="black"/>
                      <site name="r_eye_camera" pos="0.011 0 0"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <body name="l_shoulder_flexion_link" pos="0 0.08 0.13">
              <inertial pos="0 0.01 0" mass="0.05" fullinertia="0.0000104167 0.0000133333 0.0000104167 0 0 0"/>
              <joint name="l_shoulder_flexion" class="shoulder" axis="0 -1 0" range="-0.7853982 3.1415927"/>
              <geom class="visual" type="sphere" size="0.025" material="skin"/>
              <body name="l_shoulder_abduction_link">
                <inertial pos="0 0.01 -0.01" mass="0.05" fullinertia="0.0000133333 0.0000133333 0.0000133333 0 0 0"/>
                <joint name="l_shoulder_abduction" class="shoulder" axis="1 0 0" range="-0.3490659 3.1415927"/>
                <body name="l_upper_arm">
                  <inertial pos="0 0 -0.055" mass="0.25" fullinertia="0.0002854167 0.0002854167 0.0000666667 0 0 0"/>
                  <joint name="l_humeral_rotation" class="shoulder" axis="0 0 1" range="-1.5707963 1.5707963"/>
                  <geom class="visual" type="capsule" size="0.021" fromto="0 0 -0.01 0 0 -0.1" material="shirt"/>
                  <geom name="l_upper_arm_collision" class="collision" type="capsule" size="0.02"
                    fromto="0 0 -0.025 0 0 -0.095"/>
                  <body name="l_forearm" pos="0 0 -0.11">
                    <inertial pos="0 0 -0.045" mass="0.18" fullinertia="0.000139875 0.000139875 0.00003675 0 0 0"/>
                    <joint name="l_elbow" class="elbow" axis="0 -1 0" range="0 2.5307274"/>
                    <geom class="visual" type="capsule" size="0.017" fromto="0 0 0 0 0 -0.08" material="skin"/>
                    <geom name="l_forearm_collision" class="collision" type="capsule" size="0.017"
                      fromto="0 0 -0.015 0 0 -0.075"/>
                    <body name="l_wrist" pos="0 0 -0.09">
                      <inertial pos="0 0 0" mass="0.05" fullinertia="0.0000054167 0.0000054167 0.0000075 0 0 0"/>
                      <joint name="l_wrist_rotation" class="wrist" axis="0 0 1" range="-1.5707963 1.5707963"/>
                      <body name="l_hand_link">
                        <inertial pos="0 0 -0.03" mass="0.1" fullinertia="0.000046875 0.0000333333 0.0000202083 0 0 0"/>
                        <joint name="l_wrist_flexion" class="wrist" axis="0 -1 0" range="-1.2217305 1.3962634"/>
                        <geom class="visual" type="ellipsoid" size="0.012 0.021 0.026" pos="0 0 -0.026" material="skin"/>
                        <geom class="visual" type="capsule" size="0.0055" fromto="0.004 0.018 -0.012 0.012 0.026 -0.03" material="skin"/>
                        <geom name="l_hand_collision" class="collision" type="box" size="0.01 0.02 0.028" pos="0 0 -0.032"/>
                        <site name="l_hand" pos="0 0 -0.06"/>
                        <body name="l_finger" pos="0.012 0 -0.02">
                          <inertial pos="0.004 0 -0.02" mass="0.02" fullinertia="0.0000041667 0.0000027733 0.0000016067 0 0 0"/>
                          <joint name="l_gripper" class="gripper" axis="0 1 0" range="0 1.0471976"/>
                          <geom class="visual" type="capsule" size="0.0055" fromto="-0.004 0.012 -0.02 -0.004 0.012 -0.042" material="skin"/>
                          <geom class="visual" type="capsule" size="0.0055" fromto="-0.004 0 -0.022 -0.004 0 -0.045" material="skin"/>
                          <geom class="visual" type="capsule" size="0.0055" fromto="-0.004 -0.012 -0.02 -0.004 -0.012 -0.042" material="skin"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <body name="r_shoulder_flexion_link" pos="0 -0.08 0.13">
              <inertial pos="0 -0.01 0" mass="0.05" fullinertia="0.0000104167 0.0000133333 0.0000104167 0 0 0"/>
              <joint name="r_shoulder_flexion" class="shoulder" axis="0 -1 0" range="-0.7853982 3.1415927"/>
              <geom class="visual" type="sphere" size="0.025" material="skin"/>
              <body name="r_shoulder_abduction_link">
                <inertial pos="0 -0.01 -0.01" mass="0.05" fullinertia="0.0000133333 0.0000133333 0.0000133333 0 0 0"/>
                <joint name="r_shoulder_abduction" class="shoulder" axis="-1 0 0" range="-0.3490659 3.1415927"/>
                <body name="r_upper_arm">
                  <inertial pos="0 0 -0.055" mass="0.25" fullinertia="0.0002854167 0.0002854167 0.0000666667 0 0 0"/>
                  <joint name="r_humeral_rotation" class="shoulder" axis="0 0 -1" range="-1.5707963 1.5707963"/>
                  <geom class="visual" type="capsule" size="0.021" fromto="0 0 -0.01 0 0 -0.1" material="shirt"/>
                  <geom name="r_upper_arm_collision" class="collision" type="capsule" size="0.02"
                    fromto="0 0 -0.025 0 0 -0.095"/>
                  <body name="r_forearm" pos="0 0 -0.11">
                    <inertial pos="0 0 -0.045" mass="0.18" fullinertia="0.000139875 0.000139875 0.00003675 0 0 0"/>
                    <joint name="r_elbow" class="elbow" axis="0 -1 0" range="0 2.5307274"/>
                    <geom class="visual" type="capsule" size="0.017" fromto="0 0 0 0 0 -0.08" material="skin"/>
                    <geom name="r_forearm_collision" class="collision" type="capsule" size="0.017"
                      fromto="0 0 -0.015 0 0 -0.075"/>
                    <body name="r_wrist" pos="0 0 -0.09">
                      <inertial pos="0 0 0" mass="0.05" fullinertia="0.0000054167 0.0000054167 0.0000075 0 0 0"/>
                      <joint name="r_wrist_rotation" class="wrist" axis="0 0 -1" range="-1.5707963 1.5707963"/>
                      <body name="r_hand_link">
                        <inertial pos="0 0 -0.03" mass="0.1" fullinertia="0.000046875 0.0000333333 0.0000202083 0 0 0"/>
                        <joint name="r_wrist_flexion" class="wrist" axis="0 -1 0" range="-1.2217305 1.3962634"/>
                        <geom class="visual" type="ellipsoid" size="0.012 0.021 0.026" pos="0 0 -0.026" material="skin"/>
                        <geom class="visual" type="capsule" size="0.0055" fromto="0.004 -0.018 -0.012 0.012 -0.026 -0.03" material="skin"/>
                        <geom name="r_hand_collision" class="collision" type="box" size="0.01 0.02 0.028" pos="0 0 -0.032"/>
                        <site name="r_hand" pos="0 0 -0.06"/>
                        <body name="r_finger" pos="0.012 0 -0.02">
                          <inertial pos="0.004 0 -0.02" mass="0.02" fullinertia="0.0000041667 0.0000027733 0.0000016067 0 0 0"/>
                          <joint name="r_gripper" class="gripper" axis="0 1 0" range="0 1.0471976"/>
                          <geom class="visual" type="capsule" size="0.0055" fromto="-0.004 0.012 -0.02 -0.004 0.012 -0.042" material="skin"/>
                          <geom class="visual" type="capsule" size="0.0055" fromto="-0.004 0 -0.022 -0.004 0 -0.045" material="skin"/>
                          <geom class="visual" type="capsule" size="0.0055" fromto="-0.004 -0.012 -0.02 -0.004 -0.012 -0.042" material="skin"/>
                        </body>
                      </body>
                    </body>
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
    <exclude body1="pelvis" body2="chest"/>
    <exclude body1="chest" body2="head"/>
    <exclude body1="chest" body2="l_upper_arm"/>
    <exclude body1="chest" body2="r_upper_arm"/>
    <exclude body1="l_upper_arm" body2="l_forearm"/>
    <exclude body1="r_upper_arm" body2="r_forearm"/>
    <exclude body1="l_forearm" body2="l_hand_link"/>
    <exclude body1="r_forearm" body2="r_hand_link"/>
  </contact>

  <actuator>
    <position name="spine_pitch" joint="spine_pitch" class="spine"/>
    <position name="spine_roll" joint="spine_roll" class="spine"/>
    <position name="spine_yaw" joint="spine_yaw" class="spine"/>
    <position name="neck_yaw" joint="neck_yaw" class="neck"/>
    <position name="neck_pitch" joint="neck_pitch" class="neck"/>
    <position name="neck_roll" joint="neck_roll" class="neck"/>
    <position name="eyes_tilt" joint="eyes_tilt" class="eye"/>
    <position name="l_eye_pan" joint="l_eye_pan" class="eye"/>
    <position name="r_eye_pan" joint="r_eye_pan" class="eye"/>
    <position name="l_shoulder_flexion" joint="l_shoulder_flexion" class="shoulder"/>
    <position name="l_shoulder_abduction" joint="l_shoulder_abduction" class="shoulder"/>
    <position name="l_humeral_rotation" joint="l_humeral_rotation" class="shoulder"/>
    <position name="l_elbow" joint="l_elbow" class="elbow"/>
    <position name="l_wrist_rotation" joint="l_wrist_rotation" class="wrist"/>
    <position name="l_wrist_flexion" joint="l_wrist_flexion" class="wrist"/>
    <position name="l_gripper" joint="l_gripper" class="gripper"/>
    <position name="r_shoulder_flexion" joint="r_shoulder_flexion" class="shoulder"/>
    <position name="r_shoulder_abduction" joint="r_shoulder_abduction" class="shoulder"/>
    <position name="r_humeral_rotation" joint="r_humeral_rotation" class="shoulder"/>
    <position name="r_elbow" joint="r_elbow" class="elbow"/>
    <position name="r_wrist_rotation" joint="r_wrist_rotation" class="wrist"/>
    <position name="r_wrist_flexion" joint="r_wrist_flexion" class="wrist"/>
    <position name="r_gripper" joint="r_gripper" class="gripper"/>
  </actuator>

  <custom>
    <numeric name="velocity_limit/spine_pitch" data="1.5"/>
    <numeric name="velocity_limit/spine_roll" data="1.5"/>
    <numeric name="velocity_limit/spine_yaw" data="1.5"/>
    <numeric name="velocity_limit/neck_yaw" data="3.0"/>
    <numeric name="velocity_limit/neck_pitch" data="3.0"/>
    <numeric name="velocity_limit/neck_roll" data="3.0"/>
    <numeric name="velocity_limit/eyes_tilt" data="5.0"/>
    <numeric name="velocity_limit/l_eye_pan" data="5.0"/>
    <numeric name="velocity_limit/r_eye_pan" data="5.0"/>
    <numeric name="velocity_limit/l_shoulder_flexion" data="2.5"/>
    <numeric name="velocity_limit/l_shoulder_abduction" data="2.5"/>
    <numeric name="velocity_limit/l_humeral_rotation" data="2.5"/>
    <numeric name="velocity_limit/l_elbow" data="2.5"/>
    <numeric name="velocity_limit/l_wrist_rotation" data="3.0"/>
    <numeric name="velocity_limit/l_wrist_flexion" data="3.0"/>
    <numeric name="velocity_limit/l_gripper" data="3.0"/>
    <numeric name="velocity_limit/r_shoulder_flexion" data="2.5"/>
    <numeric name="velocity_limit/r_shoulder_abduction" data="2.5"/>
    <numeric name="velocity_limit/r_humeral_rotation" data="2.5"/>
    <numeric name="velocity_limit/r_elbow" data="2.5"/>
    <numeric name="velocity_limit/r_wrist_rotation" data="3.0"/>
    <numeric name="velocity_limit/r_wrist_flexion" data="3.0"/>
    <numeric name="velocity_limit/r_gripper" data="3.0"/>
  </custom>

  <keyframe>
    <key name="home" qpos="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" ctrl="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
    <key name="rest" qpos="0 0 0 0 0 0 0 0 0 0.523598776 0.174532925 0 1.047197551 0 0 0 0.523598776 0.174532925 0 1.047197551 0 0 0" ctrl="0 0 0 0 0 0 0 0 0 0.523598776 0.174532925 0 1.047197551 0 0 0 0.523598776 0.174532925 0 1.047197551 0 0 0"/>
  </keyframe>
</mujoco>
