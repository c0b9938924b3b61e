<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of the onboard identity (every onboard process shares it): publish and subscribe
     every flexstereo topic, /diagnostics, /tf, /tf_static, /clock, the ROS 2 graph topic, and the
     request/reply topics of the onboard services (rq/.../rr/..., e.g. the filter's reset and the
     live parameters). Signed by the permissions CA
     into onboard.permissions.p7s (scripts/make-test-ca.sh); subject_name must equal the subject of
     onboard.cert.pem. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="flexstereo_onboard">
      <subject_name>CN=flexstereo-onboard,O=flexstereo</subject_name>
      <validity><not_before>2024-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics><topic>rt/flexstereo/*</topic><topic>rt/diagnostics</topic><topic>rt/tf</topic><topic>rt/tf_static</topic><topic>rt/clock</topic><topic>rq/flexstereo/*</topic><topic>rr/flexstereo/*</topic><topic>ros_discovery_info</topic></topics></publish>
        <subscribe><topics><topic>rt/flexstereo/*</topic><topic>rt/diagnostics</topic><topic>rt/tf</topic><topic>rt/tf_static</topic><topic>rt/clock</topic><topic>rq/flexstereo/*</topic><topic>rr/flexstereo/*</topic><topic>ros_discovery_info</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
