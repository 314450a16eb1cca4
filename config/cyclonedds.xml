<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS configuration of craned and its tools: LOOPBACK ONLY.
  Every participant talks over 127.0.0.1 with unicast discovery, so nothing
  leaves the machine. For a real network (cranes and monitors on several
  hosts) see DEVELOPERS.md, "DDS on a real network": set NetworkInterface to
  the interface facing the crane network and list the peers (or allow
  multicast).
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <ParticipantIndex>auto</ParticipantIndex>
    </Discovery>
  </Domain>
</CycloneDDS>
