<!-- Clip insertion: the three-body spring-loaded clip (clip_plug.xml) into its
     housing (clip_socket.xml). -->
<mujoco model="clip">
  <include file="sawyer_common.xml"/>
  <worldbody>
    <light pos="0.5 0 2" dir="0 0 -1" directional="true"/>
    <geom class="world" name="table" type="box" size="0.7 0.7 0.02" pos="0.4 0 -0.02"/>
    <include file="sawyer.xml"/>
    <include file="clip_socket.xml"/>
  </worldbody>
</mujoco>
