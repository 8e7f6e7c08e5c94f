<!-- Hard drive: a 7 x 1 x 10 cm box (a 2.5-inch drive, 100 g), its long
     edge along the flange's x; rigid, so its orientation about the
     insertion axis matters. Tip sites: both ends of the leading edge and one
     3 cm up the middle. -->
<mujoco>
  <body name="plug" childclass="plug">
    <geom name="plug" type="box" size="0.035 0.005 0.05" pos="0 0 0.05" mass="0.1"/>
    <site name="tip0" pos="0 0 0.07"/>
    <site name="tip1" pos="0.03 0 0.1"/>
    <site name="tip2" pos="-0.03 0 0.1"/>
  </body>
</mujoco>
