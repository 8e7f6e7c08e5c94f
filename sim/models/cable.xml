<!-- Cable insertion: a 20-link cable (cable_plug.xml) hangs from the flange
     with the round plug at its end, into the round-plug socket. -->
<mujoco model="cable">
  <include file="sawyer_common.xml"/>
  <worldbody>
    <light pos="0.5 0 2" dir="0 0 -1" directional="true"/>
    <geom class="world" name="table" type="box" size="0.7 0.7 0.02" pos="0.4 0 -0.02"/>
    <include file="sawyer.xml"/>
    <include file="round_socket.xml"/>
  </worldbody>
</mujoco>
