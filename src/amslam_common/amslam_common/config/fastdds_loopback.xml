<?xml version="1.0" encoding="UTF-8" ?>
<!--
  amslam's default Fast DDS profile: every socket on 127.0.0.1, discovery by unicast to loopback
  peers only (no multicast, no external interface). Used by orchestrate.py, the ros2 command, every
  node's main(), the tests and the benchmarks unless AMSLAM_DDS_PROFILE says otherwise
  (see README, "Networking"). User data goes through shared memory where both ends are on this
  host (SHM locators are announced because no UDP default unicast list overrides them), else
  UDP on 127.0.0.1. Writers send heartbeats every 100 ms so a lost fragment of a large sample
  is repaired at once instead of after Fast DDS's default 3 s (50 ms cost each node about 1 %
  of a core in its event thread while an episode runs). Participants announce themselves every
  250 ms: an idle graph spends about 4 % of a core on it (bench/profile_episode.py, idle), and
  2 s halved that but left a new participant (a ros2 command, ros2 bag record) without its
  peers for up to 2 s (five ros2cli tests failed on it). The shared-memory segment of each
  participant is 16 MB: one simulator step is about 1 MB (GT depth 360 kB, GT ids 360 kB, RGB
  270 kB), more than Fast DDS's default 512 kB segment, which held the depth and id images back
  until readers freed it (mapping got them 10+ ms after the step's agent state; bench/episode.py
  13 -> 26 agent steps/s on a loaded 2-core host).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>amslam_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Unicast discovery reaches participants 0..N-1 of the domain on this host. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <sendBufferSize>8388608</sendBufferSize>
        <receiveBufferSize>8388608</receiveBufferSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>amslam_shm</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="amslam_loopback_participant" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>amslam_shm</transport_id>
          <transport_id>amslam_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <!-- Without a discovery daemon every ros2 command is a new participant: announce
               often so that peers answer it within a fraction of a second. -->
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="amslam_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
