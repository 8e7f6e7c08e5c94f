<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on this host only: loopback interface, unicast discovery to
     127.0.0.1, participant indices assigned automatically. Used by the tests
     (tests/support/netns_run) and by single-host stacks (CYCLONEDDS_URI). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- Loopback MTU is 64 kB: fewer, larger datagrams for weights and batches. -->
      <MaxMessageSize>65000B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- One index per participant on the host: room for many actors. -->
      <MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
