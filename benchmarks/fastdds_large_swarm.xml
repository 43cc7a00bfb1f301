<?xml version="1.0" encoding="UTF-8"?>
<!-- A Fast DDS profile for the graph at K = 1000 on one host (benchmarks/results/lgpf_up_k1000.txt): a shared-memory
     port that queues 16384 messages (Fast DDS's default: 512) in a 16 MB segment (default 512 kB), so that a node
     taking 1000 poses and 1000 offsets a step is not handed only the part of each burst its port could hold; UDP
     kept for discovery, on the loopback interface only. Not wired into lgpf-up yet; use it with
       FASTRTPS_DEFAULT_PROFILES_FILE=$PWD/benchmarks/fastdds_large_swarm.xml lgpf-up --robots 1000 --prompt "a heart" -->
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
