<mujoco model="hoap2 scene">
  <include file="hoap2.xml"/>

  <option timestep="0.002"/>

  <statistic center="0.12 0 0.28" extent="0.7"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-25"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
      markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
    <material name="table" rgba="0.55 0.4 0.28 1"/>
  </asset>

  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane"/>
    <body name="table" pos="0.27 0 0">
      <geom name="table_top" type="box" size="0.2 0.35 0.01" pos="0 0 0.23" material="table"/>
      <geom name="table_leg_fl" type="box" size="0.015 0.015 0.11" pos="0.18 0.33 0.11" material="table"/>
      <geom name="table_leg_fr" type="box" size="0.015 0.015 0.11" pos="0.18 -0.33 0.11" material="table"/>
      <geom name="table_leg_bl" type="box" size="0.015 0.015 0.11" pos="-0.18 0.33 0.11" material="table"/>
      <geom name="table_leg_br" type="box" size="0.015 0.015 0.11" pos="-0.18 -0.33 0.11" material="table"/>
    </body>
  </worldbody>
</mujoco>
