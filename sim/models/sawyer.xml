<!-- A Sawyer-like 7-DoF arm in primitive geometry (included inside a task's
     worldbody). Body offsets, joint ranges, masses and collision capsules are
     the published kinematics (../shared/facts/sawyer.md); every joint turns
     about its body's z. The task's plug (plug.xml, supplied by the loader) is
     mounted on the flange. -->
<mujoco>
  <body name="base" pos="0 0 0" childclass="link">
    <geom name="base" type="cylinder" size="0.09 0.04" pos="0 0 0.04" mass="2.0687"/>
    <body name="l0" pos="0 0 0.08">
      <joint name="j0" range="-3.0503 3.0503"/>
      <geom name="l0" fromto="0 0 -0.005 0 0 0.25" size="0.07" mass="5.3213"/>
      <body name="head" pos="0 0 0.2965">
        <geom name="head" type="sphere" size="0.06" mass="1.5795" contype="0" conaffinity="0"/>
      </body>
      <body name="l1" pos="0.081 0.05 0.237" quat="0.5 -0.5 0.5 0.5">
        <joint name="j1" range="-3.8095 2.2736"/>
        <geom name="l1" fromto="0 0 -0.06 0 0 0.13" size="0.068" mass="4.505"/>
        <body name="l2" pos="0 -0.14 0.1425" quat="0.7071068 0.7071068 0 0">
          <joint name="j2" range="-3.0426 3.0426"/>
          <geom name="l2" fromto="0 0 -0.15 0 0 0.26" size="0.055" mass="1.745"/>
          <body name="l3" pos="0 -0.042 0.26" quat="0.7071068 -0.7071068 0 0">
            <joint name="j3" range="-3.0439 3.0439"/>
            <geom name="l3" fromto="0 0 -0.115 0 0 0.03" size="0.055" mass="2.5097"/>
            <body name="l4" pos="0 -0.125 -0.1265" quat="0.7071068 0.7071068 0 0">
              <joint name="j4" range="-2.9761 2.9761" class="wrist"/>
              <geom name="l4" fromto="0 0 -0.13 0 0 0.27" size="0.045" mass="1.1136"/>
              <body name="l5" pos="0 0.031 0.275" quat="0.7071068 -0.7071068 0 0">
                <joint name="j5" range="-2.9761 2.9761" class="wrist"/>
                <geom name="l5" fromto="0 0 0 0 0 0.1" size="0.045" mass="1.2"/>
                <geom name="l5_side" fromto="0 0 0.1 0 -0.082 0.105" size="0.045" mass="0.3625"/>
                <body name="l6" pos="0 -0.11 0.1053" quat="0.0616 0.0616 -0.7044 0.7044">
                  <joint name="j6" range="-4.7124 4.7124" class="wrist"/>
                  <geom name="l6" type="cylinder" size="0.045 0.02" mass="0.3292"/>
                  <body name="flange" pos="0 0 0.0245">
                    <include file="plug.xml"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujoco>
