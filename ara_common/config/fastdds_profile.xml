<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS transports for the tests, the demo and bringup on one machine.
     The default shared-memory segment (0.5 MB) is smaller than one 320x240 point cloud, so clouds
     went over UDP fragments, and best-effort (sensor-data QoS) readers lost most of them whenever a
     fragment was dropped. A 16 MB segment carries a 640x480 cloud in one piece. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>ara_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
      <maxMessageSize>16777216</maxMessageSize>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>ara_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="ara_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>ara_shm</transport_id>
        <transport_id>ara_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
