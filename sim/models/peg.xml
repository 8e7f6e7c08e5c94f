<!-- Peg-in-hole. The socket: a 3 cm floor and four 3 cm walls around a
     square 2.2 cm hole (1 mm clearance per side for the 2 cm peg), 5 cm deep
     to the rim, with a 6 mm 45-degree chamfer. Goal sites: where the plug's
     tip sites are when it sits on the floor; opening sites: where they are
     when the tip is at the rim. -->
<mujoco model="peg">
  <include file="sawyer_common.xml"/>
  <worldbody>
    <light pos="0.5 0 2" dir="0 0 -1" directional="true"/>
    <geom class="world" name="table" type="box" size="0.7 0.7 0.02" pos="0.4 0 -0.02"/>
    <include file="sawyer.xml"/>
    <body name="socket" pos="0.55 0.1 0" childclass="world">
      <geom name="floor" type="box" size="0.041 0.041 0.015" pos="0 0 0.015"/>
      <!-- Each wall: an inner strip that stops where the chamfer begins, an outer
           strip to the rim; the chamfer boxes' faces run from the inner strip's
           top edge up to the rim at 45 degrees. -->
      <geom name="wall_px_in" type="box" size="0.003 0.041 0.022" pos="0.014 0 0.052"/>
      <geom name="wall_nx_in" type="box" size="0.003 0.041 0.022" pos="-0.014 0 0.052"/>
      <geom name="wall_py_in" type="box" size="0.011 0.003 0.022" pos="0 0.014 0.052"/>
      <geom name="wall_ny_in" type="box" size="0.011 0.003 0.022" pos="0 -0.014 0.052"/>
      <geom name="wall_px_out" type="box" size="0.012 0.041 0.025" pos="0.029 0 0.055"/>
      <geom name="wall_nx_out" type="box" size="0.012 0.041 0.025" pos="-0.029 0 0.055"/>
      <geom name="wall_py_out" type="box" size="0.017 0.012 0.025" pos="0 0.029 0.055"/>
      <geom name="wall_ny_out" type="box" size="0.017 0.012 0.025" pos="0 -0.029 0.055"/>
      <geom name="chamfer_px" type="box" size="0.00424 0.041 0.004" pos="0.01683 0 0.07417" euler="0 -0.785398 0"/>
      <geom name="chamfer_nx" type="box" size="0.00424 0.041 0.004" pos="-0.01683 0 0.07417" euler="0 0.785398 0"/>
      <geom name="chamfer_py" type="box" size="0.041 0.00424 0.004" pos="0 0.01683 0.07417" euler="0.785398 0 0"/>
      <geom name="chamfer_ny" type="box" size="0.041 0.00424 0.004" pos="0 -0.01683 0.07417" euler="-0.785398 0 0"/>
      <site name="goal0" pos="0 0 0.03"/>
      <site name="goal1" pos="0 0 0.06"/>
      <site name="opening0" pos="0 0 0.08"/>
      <site name="opening1" pos="0 0 0.11"/>
    </body>
  </worldbody>
</mujoco>
