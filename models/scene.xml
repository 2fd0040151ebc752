<!-- One free e-puck on a floor, for viewing and for the model test. The robot file holds no
     free joint (an arena of N robots adds those), so it is attached under a free body here. -->
<mujoco model="epuck scene">

  <compiler autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>

  <statistic center="0 0 0.03" extent="0.3"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-25"/>
  </visual>

  <asset>
    <texture type="2d" name="groundplane" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
      width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
      reflectance="0.2"/>
    <model name="epuck" file="epuck.xml"/>
  </asset>

  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" contype="0"
      conaffinity="1"/>
    <body name="robot">
      <freejoint name="robot"/>
      <attach model="epuck" body="epuck" prefix="epuck/"/>
    </body>
  </worldbody>
</mujoco>
