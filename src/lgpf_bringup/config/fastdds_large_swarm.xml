<?xml version="1.0" encoding="UTF-8"?>
<!-- The Fast DDS profile of a large simulated swarm on one host (lgpf_bringup.dds_profile: lgpf-up and
     sim.launch.py give it to the swarm-wide processes from dds_profile.LARGE_SWARM_ROBOTS robots on, when the RMW is
     Fast DDS, discovery is LOCALHOST and the user names no profile of their own). A shared-memory port that queues
     16384 messages (Fast DDS's default: 512) in a 16 MB segment (default 512 kB), so that a node taking a burst of
     K poses and K offsets a step is not handed only the part its port could hold (a full port drops, it does not
     block); UDP kept for discovery, on the loopback interface only, so DDS stays on this host as
     ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST asks. Measurements: benchmarks/results/lgpf_up_k1000.txt. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>lgpf_shm_large</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
        <port_queue_capacity>16384</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>lgpf_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="lgpf_large_swarm" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>lgpf_shm_large</transport_id>
          <transport_id>lgpf_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
