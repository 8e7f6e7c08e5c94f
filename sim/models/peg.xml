<!-- Peg-in-hole: a 2 cm peg, free to spin about its axis, into the
     round-plug socket (round_socket.xml). -->
<mujoco model="peg">
  <include file="sawyer_common.xml"/>
  <worldbody>
    <light pos="0.5 0 2" dir="0 0 -1" directional="true"/>
    <geom class="world" name="table" type="box" size="0.7 0.7 0.02" pos="0.4 0 -0.02"/>
    <include file="sawyer.xml"/>
    <include file="round_socket.xml"/>
  </worldbody>
</mujoco>
