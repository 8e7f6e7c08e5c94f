<!-- Clip: three bodies. A body (1.6 x 0.8 x 2 cm) on the flange and two
     prongs (4 cm, 3 mm thick) on spring-loaded hinges 1.2 cm apart at its
     far end. At rest each prong leans 0.1 rad inward (springref), pinching
     the tips to 1 mm apart; inserted, they straddle the housing's 4 mm rib
     and press on it. Tip sites: each prong's tip and the body's end. -->
<mujoco>
  <body name="plug" childclass="plug">
    <geom name="clip_body" type="box" size="0.008 0.004 0.01" pos="0 0 0.01" mass="0.02"/>
    <site name="tip2" pos="0 0 0.02"/>
    <body name="prong_p" pos="0.006 0 0.02">
      <joint name="prong_p" axis="0 1 0" stiffness="0.4" springref="-0.1" damping="0.005" range="-0.4 0.4" limited="true"/>
      <geom name="prong_p" type="box" size="0.0015 0.004 0.02" pos="0 0 0.02" mass="0.003"/>
      <site name="tip0" pos="0 0 0.04"/>
    </body>
    <body name="prong_n" pos="-0.006 0 0.02">
      <joint name="prong_n" axis="0 1 0" stiffness="0.4" springref="0.1" damping="0.005" range="-0.4 0.4" limited="true"/>
      <geom name="prong_n" type="box" size="0.0015 0.004 0.02" pos="0 0 0.02" mass="0.003"/>
      <site name="tip1" pos="0 0 0.04"/>
    </body>
  </body>
</mujoco>
