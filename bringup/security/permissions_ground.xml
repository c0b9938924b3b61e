<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of the ground-station identity: it reads only what the radio link is for — estimates,
     depth summaries and previews, the wing prior, /diagnostics, /tf — and publishes only the ROS 2
     graph topic. Raw streams (stereo/pair, imu1/2, depth/image...) are denied: a ground tool cannot
     pull 14 MB/s of image pairs over the radio by subscribing to them. Signed into
     ground.permissions.p7s (scripts/make-test-ca.sh). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="flexstereo_ground">
      <subject_name>CN=flexstereo-ground,O=flexstereo</subject_name>
      <validity><not_before>2024-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics><topic>ros_discovery_info</topic></topics></publish>
        <subscribe><topics>
          <topic>rt/flexstereo/baseline</topic><topic>rt/flexstereo/depth/summary</topic>
          <topic>rt/flexstereo/depth/preview/compressed</topic><topic>rt/flexstereo/prior</topic>
          <topic>rt/diagnostics</topic><topic>rt/tf</topic><topic>rt/tf_static</topic><topic>ros_discovery_info</topic>
        </topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
