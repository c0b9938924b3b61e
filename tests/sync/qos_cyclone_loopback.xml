<?xml version="1.0" encoding="UTF-8"?>
<!-- Test overlay on bringup/qos/flexstereo_qos.xml: a participant on UDP over loopback only, with
     127.0.0.1 as initial peer, so it meets the Cyclone camera driver (unicast discovery on lo) while every
     role keeps the shipped profile. 4 MiB socket buffers for the fragments of best-effort images. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>sync_loopback_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="sync_loopback_participant">
      <rtps>
        <builtin>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <userTransports><transport_id>sync_loopback_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
