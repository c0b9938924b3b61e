<?xml version="1.0" encoding="UTF-8"?>
<!-- Test profile: our runtime on UDP over loopback only, with 127.0.0.1 as initial peer, so it meets the
     Cyclone peer (unicast discovery on lo, which has no MULTICAST flag here). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="loopback_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <userTransports><transport_id>loopback_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <data_writer profile_name="state">
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
    </data_writer>
    <data_reader profile_name="state">
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
    </data_reader>
    <!-- The rest of the roles a component asks for (interop_services runs the real baseline_filter). -->
    <data_writer profile_name="sensor">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability></qos>
    </data_writer>
    <data_reader profile_name="sensor">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability></qos>
    </data_reader>
    <data_writer profile_name="latched">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="latched">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_reader>
    <data_writer profile_name="service">
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
    </data_writer>
    <data_reader profile_name="service">
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
    </data_reader>
  </profiles>
</dds>
