<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS across the hosts of one stack (learning host, actor hosts,
     robot host): installed as /etc/ddpgfd/cyclonedds.xml on each, named by
     bus.dds_config in /etc/ddpgfd/common.toml. Edit it per host:
     - Interfaces: the interface that joins the hosts. "autodetermine" picks
       the first multicast-capable non-loopback one, right on a host with one
       LAN interface; on a host with several name it (ip -br addr):
       <NetworkInterface name="enp3s0"/>.
     - Discovery: multicast by default. Where multicast does not pass between
       the hosts (another subnet, a switch that drops it), list every host of
       the stack as a peer and turn multicast off (tests/integration/three_host_test.sh
       runs that way):
         <General>... <AllowMulticast>false</AllowMulticast> </General>
         <Discovery>... <Peers><Peer address="10.0.0.1"/><Peer address="10.0.0.2"/></Peers> </Discovery>
     DDS Security (bus.dds_security) is required with this file: it is not
     host-local, so a process without credentials refuses to start. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
    </General>
    <Discovery>
      <!-- Participant indices (and their unicast discovery ports) assigned on
           each host: room for 16 actors and more per host. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>
    </Discovery>
  </Domain>
</CycloneDDS>
