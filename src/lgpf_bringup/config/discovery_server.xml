<?xml version="1.0" encoding="UTF-8" ?>
<!-- The base host's Fast DDS discovery server (lgpf_bringup.discovery_server, base.launch.py discovery:=server):
     its lease is short so that a base that restarts is a fresh server to every client. A client that still
     holds the lease of a server that died keeps that server's stale discovery state and never rediscovers
     through the restarted one (Fast DDS 2.14); the server therefore starts only after this lease has run
     out (lgpf_bringup.discovery_server), and every client has dropped the old one. The announcement keeps
     the lease alive four times per lease on a lossy link. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="lgpf_discovery_server" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration><sec>4</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
