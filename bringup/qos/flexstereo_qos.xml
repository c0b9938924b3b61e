<?xml version="1.0" encoding="UTF-8"?>
<!--
  flexstereo QoS profiles (Fast DDS 2.9). Components ask for a *role*; the role names a data_writer and
  a data_reader profile below. Launch files may map single topics to other roles (topic_roles).
  Data-sharing is OFF everywhere: with automatic data-sharing on bounded types we measured lost
  samples right after matching (tests/msgs); SHM already gives sub-millisecond pairs (docs/performance.md).
  Compatibility with ROS 2 tools (docs/messages.md): a RELIABLE writer serves both reliable and
  best-effort readers; a best-effort writer serves only best-effort readers (sensor_data QoS);
  a TRANSIENT_LOCAL writer serves volatile and transient-local readers.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- 690 KB stereo pairs: the default 512 KiB segment drops them into UDP fallback/resends.
           4 MiB segments hold several pairs (docs/performance.md, image-pair transport: p50 0.23 ms). -->
      <transport_descriptor>
        <transport_id>flexstereo_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
        <port_queue_capacity>512</port_queue_capacity>
        <maxMessageSize>4194304</maxMessageSize>
      </transport_descriptor>
      <!-- Enlarged socket buffers so fragments of large samples are not dropped by the kernel. -->
      <transport_descriptor>
        <transport_id>flexstereo_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="flexstereo_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>flexstereo_shm</transport_id>
          <transport_id>flexstereo_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- UDP only (no SHM): what a link between two hosts uses; also for measuring the UDP path locally. -->
    <participant profile_name="flexstereo_participant_udp">
      <rtps>
        <userTransports>
          <transport_id>flexstereo_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Intra-process only: the participant ignores every participant of another process (and host)
         and announces no locator, so it reaches only the readers and writers of its own process
         (Fast DDS intra-process delivery; its multicast discovery has TTL 0) and no other participant
         ever sends it a sample. The offline run (`flexstereo eval`: every component in one process, in
         lockstep) uses it, so two offline runs, or a live pipeline beside one, never mix. -->
    <participant profile_name="flexstereo_participant_isolated">
      <rtps>
        <builtin>
          <discovery_config>
            <ignoreParticipantFlags>FILTER_DIFFERENT_HOST|FILTER_DIFFERENT_PROCESS</ignoreParticipantFlags>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- sensor: IMU and other high-rate streams. ROS sensor_data: KEEP_LAST 5, BEST_EFFORT, VOLATILE.
         Our own readers keep a deeper queue so a busy executor never loses IMU samples locally. -->
    <data_writer profile_name="sensor">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="sensor">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>400</depth></historyQos></topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- state: estimates, measurements, summaries, diagnostics. ROS default QoS: KEEP_LAST 10,
         RELIABLE, VOLATILE; 50 ms heartbeats bound the latency of a repair under loss (docs/deployment.md). -->
    <data_writer profile_name="state">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>10000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="state">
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

    <!-- latched: configuration such as the wing prior and camera info, like /tf_static:
         RELIABLE + TRANSIENT_LOCAL, KEEP_LAST 1, so late joiners get the last value. -->
    <data_writer profile_name="latched">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="latched">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- image_pair: 690 KB synchronized stereo pairs on board. RELIABLE so ROS tools with default QoS
         match and the on-board consumers see every pair (SHM: no loss in practice); a short history
         and a bounded blocking time keep a stalled reader from stalling the camera. Unbounded types
         need the dynamic memory policy (docs/deployment.md). -->
    <data_writer profile_name="image_pair">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>20000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
      <times><heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod></times>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="image_pair">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <!-- image: depth maps, disparity, point clouds (outputs): best effort, latest wins. -->
    <data_writer profile_name="image">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="image">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos></topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>
    <!-- camera: raw images and camera infos from ROS 2 camera drivers (stereo_sync's inputs), ROS
         sensor_data QoS (REP-2003): best effort, volatile, keep last 5. A best-effort reader also gets
         the data of a driver's reliable writer. Keep last 10 on our side covers a short executor stall;
         unbounded types need the dynamic memory policy. -->
    <data_writer profile_name="camera">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="camera">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>
    <!-- clock: /clock (rosgraph_msgs/Clock), as rclcpp's ClockQoS: best effort, keep last 1. Only the
         newest time matters; a late sample is worse than none. -->
    <data_writer profile_name="clock">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="clock">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_reader>
    <!-- service: ROS 2 services (rq/<name>Request, rr/<name>Reply; docs/runtime.md, "Services"), as
         rmw_qos_profile_services_default: RELIABLE, VOLATILE, KEEP_LAST 10. A reply is written only
         once the client's reply reader matched, so volatile loses none; 50 ms heartbeats as `state`. -->
    <data_writer profile_name="service">
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="service">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
