<!-- Peg: a 6 cm cylinder, 1 cm radius, free to spin about its axis (the
     flange's z, pointing away from the arm). Tip sites: tip0 at the far end,
     tip1 3 cm up the axis. -->
<mujoco>
  <body name="plug" childclass="plug">
    <joint name="plug_spin"/>
    <geom name="plug" type="cylinder" size="0.01 0.03" pos="0 0 0.03" mass="0.05"/>
    <site name="tip0" pos="0 0 0.06"/>
    <site name="tip1" pos="0 0 0.03"/>
  </body>
</mujoco>
