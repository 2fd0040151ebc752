<!-- e-puck (GCtronic / EPFL), robot only: the arena adds the free joint, options and compiler.
     Dimensions and their sources: models/README.md. Frame: x forward, y left, z up. -->
<mujoco model="epuck">
  <default>
    <default class="epuck">
      <geom contype="0" conaffinity="0" density="0"/>
      <joint type="hinge" axis="0 1 0" damping="0.00001" armature="0.000015"/>
      <velocity kv="0.005" ctrlrange="-6.28 6.28" forcerange="-0.01 0.01"/>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" mass="0"/>
      </default>
      <default class="shell">
        <!-- Robot-robot and robot-obstacle contact (bit 2). A sphere is exact for the round
             body in the plane and the cheapest pair test; the floor never sees this bit. -->
        <geom type="sphere" group="3" contype="2" conaffinity="2" condim="1" mass="0.13"/>
      </default>
      <default class="wheel">
        <!-- Floor contact only (bit 1): one sphere contact per wheel. -->
        <geom type="sphere" size="0.0205" group="3" contype="1" conaffinity="0" condim="3"
          friction="1.0 0.005 0.0001" mass="0.012"/>
      </default>
      <default class="slider">
        <!-- Front and rear support nubs: frictionless floor contact; priority makes their condim 1 win over the floor's. -->
        <geom type="sphere" size="0.004" group="3" contype="1" conaffinity="0" condim="1" priority="1"
          mass="0.001"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="shell" rgba="0.55 0.8 0.55 1"/>
    <material name="board" rgba="0.2 0.35 0.2 1"/>
    <material name="tyre" rgba="0.1 0.1 0.1 1"/>
    <material name="nose" rgba="0.95 0.95 0.2 1"/>
  </asset>

  <worldbody>
    <body name="epuck" childclass="epuck">
      <geom name="shell" class="shell" size="0.037" pos="0 0 0.025"/>
      <geom name="body" class="visual" type="cylinder" size="0.037 0.0225" pos="0 0 0.0255"
        material="shell"/>
      <geom name="top" class="visual" type="cylinder" size="0.036 0.0025" pos="0 0 0.0505"
        material="board"/>
      <geom name="nose" class="visual" type="box" size="0.006 0.004 0.0026" pos="0.03 0 0.0505"
        material="nose"/>
      <geom name="front_slider" class="slider" pos="0.025 0 0.004"/>
      <geom name="rear_slider" class="slider" pos="-0.025 0 0.004"/>
      <body name="left_wheel" pos="0 0.0265 0.0205">
        <joint name="left_wheel"/>
        <geom name="left_wheel" class="wheel"/>
        <geom class="visual" type="cylinder" size="0.0205 0.0015" zaxis="0 1 0" material="tyre"/>
      </body>
      <body name="right_wheel" pos="0 -0.0265 0.0205">
        <joint name="right_wheel"/>
        <geom name="right_wheel" class="wheel"/>
        <geom class="visual" type="cylinder" size="0.0205 0.0015" zaxis="0 1 0" material="tyre"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_wheel" class="epuck" joint="left_wheel"/>
    <velocity name="right_wheel" class="epuck" joint="right_wheel"/>
  </actuator>
</mujoco>
