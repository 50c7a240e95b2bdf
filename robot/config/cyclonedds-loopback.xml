<?xml version="1.0" encoding="UTF-8"?>
<!-- CycloneDDS (unitree_sdk2, unitree_mujoco) restricted to loopback so that it finds omnidp's
     Fast DDS participants: CYCLONEDDS_URI=file://$PWD/robot/config/cyclonedds-loopback.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
