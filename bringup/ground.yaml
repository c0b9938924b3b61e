# The ground station: records what comes over the radio link from bringup/onboard.yaml — estimates,
# depth summaries and previews, the wing prior, diagnostics — to one MCAP file (Foxglove, rosbag2), and
# serves the same topics live to Foxglove (ws://localhost:8765 on this host, docs/bridge.md; it subscribes over the
# link only to what a Foxglove client opens). `flexstereo monitor` works beside it (docs/monitor.md).
# UDP only, telemetry reader profiles (qos/telemetry_qos.xml).
#   flexstereo launch bringup/ground.yaml --arg out=/abs/ground.mcap [--arg bridge_port=8765]
#     [--arg participant=flexstereo_ground_secure]   DDS-Security (docs/deployment.md)
qos: qos/flexstereo_qos.xml
qos_overlays: [qos/telemetry_qos.xml, qos/secure_qos.xml]
participant_profile: ${participant:-flexstereo_ground}
namespace: /flexstereo
topic_roles:
  /flexstereo/baseline: telemetry_state
  /flexstereo/depth/summary: telemetry_state
  /flexstereo/depth/preview/compressed: telemetry_preview
processes:
  - name: ground
    components:
      - type: mcap_recorder
        name: recorder
        parameters:
          out: "${out}"
          topics:
            baseline: flexstereo_msgs/msg/BaselineEstimate
            depth/summary: flexstereo_msgs/msg/DepthSummary
            depth/preview/compressed: sensor_msgs/msg/CompressedImage
            prior: flexstereo_msgs/msg/BaselinePrior
            /diagnostics: diagnostic_msgs/msg/DiagnosticArray
          roles: {prior: latched}
      - type: foxglove_bridge
        name: foxglove_bridge
        parameters: {port: ${bridge_port:-8765}, topics: ["^/flexstereo/.*", "^/diagnostics$", "^/tf$"]}
