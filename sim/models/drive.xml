<!-- Hard-drive insertion: the drive (drive_plug.xml) into a chassis bay
     (drive_socket.xml), which may be turned about z at reset. -->
<mujoco model="drive">
  <include file="sawyer_common.xml"/>
  <worldbody>
    <light pos="0.5 0 2" dir="0 0 -1" directional="true"/>
    <geom class="world" name="table" type="box" size="0.7 0.7 0.02" pos="0.4 0 -0.02"/>
    <include file="sawyer.xml"/>
    <include file="drive_socket.xml"/>
  </worldbody>
</mujoco>
