<?xml version="1.0" encoding="UTF-8"?>
<!--
  DDS-Security identities (Fast DDS 2.9 builtin plugins: PKI-DH authentication, Access-Permissions,
  AES-GCM-GMAC), loaded as a `qos_overlays:` entry after flexstereo_qos.xml and telemetry_qos.xml.
  The profiles only name files; nothing is read until a launch file selects one with
  `participant_profile` (bringup/onboard.yaml, bringup/ground.yaml: `participant` argument).
  Files live in /etc/flexstereo/security (the compose file and scripts/test-deploy.sh mount them there):
  ca.cert.pem (identity and permissions CA), IDENT.cert.pem / IDENT.key.pem, governance.p7s and
  IDENT.permissions.p7s signed by the CA. scripts/make-test-ca.sh creates a test set;
  bringup/security/ holds the unsigned documents.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- The link's UDP with datagrams up to 64 KB instead of 8 KB. Fast DDS 2.9.1 groups submessages
           up to the transport's maxMessageSize without reserving room for the RTPS encryption overhead,
           then asserts (abort) when it appends its statistics submessage to the encrypted message
           (RTPSMessageGroup::send -> add_statistics_submessage). A stage announcing many endpoints
           (e.g. depth with its services) fills an 8 KB group during discovery and was killed that
           way at start; a group of 64 KB is never filled by discovery. Data fragments are sized with
           the overhead accounted for, so large samples are unaffected. -->
      <transport_descriptor>
        <transport_id>flexstereo_link_udp_secure</transport_id>
        <type>UDPv4</type>
        <maxMessageSize>65000</maxMessageSize>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- Onboard: flexstereo_link with the onboard identity. -->
    <participant profile_name="flexstereo_link_secure">
      <rtps>
        <userTransports>
          <transport_id>flexstereo_link_shm</transport_id>
          <transport_id>flexstereo_link_udp_secure</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <propertiesPolicy>
          <properties>
          <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
          <property><name>dds.sec.auth.builtin.PKI-DH.identity_ca</name><value>file:///etc/flexstereo/security/ca.cert.pem</value></property>
          <property><name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name><value>file:///etc/flexstereo/security/onboard.cert.pem</value></property>
          <property><name>dds.sec.auth.builtin.PKI-DH.private_key</name><value>file:///etc/flexstereo/security/onboard.key.pem</value></property>
          <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
          <property><name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name><value>file:///etc/flexstereo/security/ca.cert.pem</value></property>
          <property><name>dds.sec.access.builtin.Access-Permissions.governance</name><value>file:///etc/flexstereo/security/governance.p7s</value></property>
          <property><name>dds.sec.access.builtin.Access-Permissions.permissions</name><value>file:///etc/flexstereo/security/onboard.permissions.p7s</value></property>
          <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
          </properties>
        </propertiesPolicy>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- Ground station: flexstereo_ground with the ground identity. -->
    <participant profile_name="flexstereo_ground_secure">
      <rtps>
        <userTransports>
          <transport_id>flexstereo_link_udp_secure</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <propertiesPolicy>
          <properties>
          <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
          <property><name>dds.sec.auth.builtin.PKI-DH.identity_ca</name><value>file:///etc/flexstereo/security/ca.cert.pem</value></property>
          <property><name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name><value>file:///etc/flexstereo/security/ground.cert.pem</value></property>
          <property><name>dds.sec.auth.builtin.PKI-DH.private_key</name><value>file:///etc/flexstereo/security/ground.key.pem</value></property>
          <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
          <property><name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name><value>file:///etc/flexstereo/security/ca.cert.pem</value></property>
          <property><name>dds.sec.access.builtin.Access-Permissions.governance</name><value>file:///etc/flexstereo/security/governance.p7s</value></property>
          <property><name>dds.sec.access.builtin.Access-Permissions.permissions</name><value>file:///etc/flexstereo/security/ground.permissions.p7s</value></property>
          <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
          </properties>
        </propertiesPolicy>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
