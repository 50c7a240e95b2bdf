<!-- Default scene for `omnidp sim`: MJCF worldbody elements, in world coordinates (x forward of
     the robot's start, z up, floor at 0). The robot stands at the origin, pelvis at 0.793 m. -->
<scene>
  <geom name="floor" type="plane" size="10 10 0.1" rgba="0.8 0.8 0.8 1"/>
  <!-- Table in front: top at 0.75 m, 0.35..1.05 m ahead. -->
  <body name="table" pos="0.70 0 0.375">
    <geom name="table_top" type="box" size="0.35 0.60 0.375" rgba="0.6 0.4 0.2 1"/>
  </body>
  <body name="box_red" pos="0.50 -0.20 0.80">
    <freejoint/>
    <geom type="box" size="0.05 0.05 0.05" mass="0.2" rgba="0.9 0.1 0.1 1"/>
  </body>
  <body name="box_blue" pos="0.60 0.25 0.79">
    <freejoint/>
    <geom type="box" size="0.06 0.04 0.04" mass="0.2" rgba="0.1 0.1 0.9 1"/>
  </body>
  <body name="cup_1" pos="0.45 0.05 0.80">
    <freejoint/>
    <geom type="cylinder" size="0.04 0.05" mass="0.1" rgba="0.9 0.9 0.9 1"/>
  </body>
  <body name="cup_2" pos="0.65 -0.35 0.80">
    <freejoint/>
    <geom type="cylinder" size="0.035 0.05" mass="0.1" rgba="0.2 0.8 0.2 1"/>
  </body>
  <!-- Obstacles around the robot and targets behind and beside it (outside a head camera's view). -->
  <geom name="shelf_left" type="box" pos="0.0 0.85 0.6" size="0.25 0.15 0.6" rgba="0.5 0.5 0.5 1"/>
  <geom name="bin_behind" type="box" pos="-0.7 0.0 0.25" size="0.2 0.3 0.25" rgba="0.3 0.3 0.6 1"/>
  <geom name="target_behind" type="sphere" pos="-0.6 0.3 0.6" size="0.06" rgba="1 0.8 0 1"/>
  <geom name="target_right" type="sphere" pos="0.1 -0.7 0.9" size="0.05" rgba="1 0.5 0 1"/>
  <geom name="wall_back" type="box" pos="-2.0 0 1.0" size="0.05 3 1.0" rgba="0.9 0.9 0.85 1"/>
</scene>
