<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on the loopback interface only: for the simulated machine, tests and a monitor on
     the controller itself. Nothing is sent to any other address: no multicast, and discovery by
     unicast to 127.0.0.1 with automatic participant indices (at most 30 processes per domain on
     this host). For a shop floor network, copy this file, name the controller's interface and
     allow multicast (or list the monitors' hosts as peers). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
