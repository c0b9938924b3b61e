<?xml version="1.0" encoding="UTF-8"?>
<!--
  The radio link between the aircraft and the ground station (Fast DDS 2.9), loaded after
  flexstereo_qos.xml as a `qos_overlays:` entry (bringup/onboard.yaml, bringup/ground.yaml).
  What crosses the link: only topics the ground subscribes to (DDS sends nothing to a topic without a
  matched reader; with DDS-Security the ground's permissions also forbid the raw streams). The launch
  files map those topics to the roles below:
    telemetry_state    estimates, summaries: RELIABLE, 20 ms heartbeats so a lost sample is repaired
                       in tens of ms (the 3 s default gives p50 ~ 5 s at 20 % loss, docs/deployment.md).
    telemetry_preview  JPEG depth previews: RELIABLE KEEP_LAST 2 (fragments are repaired; a newer
                       preview replaces an old one, so under loss the rate drops but what arrives is
                       whole and fresh), sent asynchronously through the writer's own flow controller:
                       at most 1 MB/s (8 Mbit/s) in 20 ms slices, so bursts and repairs cannot flood the
                       radio. The cap must stay above the nominal preview stream (720x480 JPEG ~25 kB at
                       the pair rate): below it every preview is replaced while still in flight and
                       almost none arrive (docs/deployment.md). A best-effort ROS tool still matches.
  Restarts: participants re-announce every 0.5 s (default 3 s), so a respawned stage is matched and
  gets the latched prior within seconds (measured recovery in docs/deployment.md).
  Link UDP messages are at most 8 KB (default 64 KB): a lost IP packet then costs an 8 KB DDS
  fragment (6 packets), not a whole 64 KB datagram of ~45 packets that must all arrive. Not smaller:
  a participant fragments every sample at its smallest transport limit, SHM included (stereo pairs
  on board), and the DDS-Security handshake (~5 kB: certificate + permissions) must fit one message.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- flexstereo_shm (flexstereo_qos.xml), port health check kept at Fast DDS's 1 s default on
           purpose. A process that opens a peer's SHM port checks that its listener answers within this
           time; if not, it deletes the port and makes a new one, and the (alive, only busy) peer never
           receives over SHM again. At 50 ms that happened under load: 3 of 5 deploy-suite runs had a
           stage that never got the latched prior. The price of 1 s: a stage respawned after kill -9
           gets the prior 1-2 s later. -->
      <transport_descriptor>
        <transport_id>flexstereo_link_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
        <port_queue_capacity>512</port_queue_capacity>
        <maxMessageSize>4194304</maxMessageSize>
        <healthy_check_timeout_ms>1000</healthy_check_timeout_ms>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>flexstereo_link_udp</transport_id>
        <type>UDPv4</type>
        <maxMessageSize>8192</maxMessageSize>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- Onboard processes: SHM between the stages on the aircraft, link UDP to the ground. -->
    <participant profile_name="flexstereo_link">
      <rtps>
        <userTransports>
          <transport_id>flexstereo_link_shm</transport_id>
          <transport_id>flexstereo_link_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- Ground station: link UDP only. -->
    <participant profile_name="flexstereo_ground">
      <rtps>
        <userTransports>
          <transport_id>flexstereo_link_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <data_writer profile_name="telemetry_state">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>10000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>50</depth></historyQos></topic>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="telemetry_state">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos></topic>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="telemetry_preview">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
        <publishMode>
          <kind>ASYNCHRONOUS</kind>
        </publishMode>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <!-- Fast DDS 2.9's XML has no flow_controller_descriptor_list (2.10+); a writer's throughputController
           gives it its own rate-limiting flow controller (asynchronous publish mode required). -->
      <throughputController><bytesPerPeriod>20000</bytesPerPeriod><periodMillisecs>20</periodMillisecs></throughputController>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="telemetry_preview">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
