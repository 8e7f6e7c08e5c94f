<!-- Shared by every task file (included at the top level): compiler and
     physics options, the arm's default classes, and its joint-velocity
     actuators. Numbers: ../shared/facts/sawyer.md. -->
<mujoco>
  <compiler angle="radian" autolimits="true" inertiafromgeom="true"/>
  <!-- 2 ms Euler steps; the agent acts every kControlPeriod (sim/insertion_task.h).
       Dense constraint Jacobians: MuJoCo's "auto" goes sparse from nv = 60, which
       only the cable reaches (nv 67), and there dense steps 1.4x faster (3,819 ->
       5,352 mj_step/s, 2026-12-24); the state after 2,000 steps differs by 6e-13,
       float rounding. The others (nv <= 10) were dense already. -->
  <option timestep="0.002" integrator="Euler" cone="elliptic" impratio="4" jacobian="dense"/>
  <size nconmax="400" njmax="1200"/>

  <default>
    <!-- Arm links collide with the world and the plug, never with each other
         (contype 2 / conaffinity 1); world and plug geoms use 1 / 3. -->
    <default class="link">
      <geom type="capsule" contype="2" conaffinity="1" rgba="0.55 0.1 0.1 1" condim="3"/>
      <joint type="hinge" axis="0 0 1" armature="1" damping="0.1" frictionloss="0.3" limited="true"/>
      <default class="wrist">
        <joint frictionloss="0.1"/>
      </default>
    </default>
    <default class="world">
      <geom contype="1" conaffinity="3" rgba="0.6 0.6 0.65 1" condim="3" friction="0.8 0.005 0.0001"
            solref="0.004 1" solimp="0.95 0.99 0.001"/>
    </default>
    <!-- The plug's own joints (spin, prongs, cable links) are passive. -->
    <default class="plug">
      <geom contype="1" conaffinity="3" rgba="0.2 0.5 0.9 1" condim="4" friction="0.5 0.005 0.0001"
            solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <joint type="hinge" axis="0 0 1" armature="0.0001" damping="0.002" limited="false"/>
    </default>
    <site size="0.003" rgba="0 1 0 1"/>
  </default>

  <!-- Joint-velocity servos: force = kv (ctrl - qdot), bounded by the effort
       limits; ctrl bounded by the velocity limits (rad/s). -->
  <actuator>
    <velocity name="v0" joint="j0" kv="200" ctrlrange="-1.74 1.74" forcerange="-80 80"/>
    <velocity name="v1" joint="j1" kv="200" ctrlrange="-1.328 1.328" forcerange="-80 80"/>
    <velocity name="v2" joint="j2" kv="120" ctrlrange="-1.957 1.957" forcerange="-40 40"/>
    <velocity name="v3" joint="j3" kv="120" ctrlrange="-1.957 1.957" forcerange="-40 40"/>
    <velocity name="v4" joint="j4" kv="40" ctrlrange="-3.485 3.485" forcerange="-9 9"/>
    <velocity name="v5" joint="j5" kv="40" ctrlrange="-3.485 3.485" forcerange="-9 9"/>
    <velocity name="v6" joint="j6" kv="40" ctrlrange="-4.545 4.545" forcerange="-9 9"/>
  </actuator>
</mujoco>
