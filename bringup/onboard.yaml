# The aircraft: sensors, estimation and depth on the onboard computer (stages talk over SHM), and the
# radio link to the ground station (bringup/ground.yaml) over UDP with the telemetry profile
# (qos/telemetry_qos.xml): estimates and depth summaries reliable with 20 ms heartbeats, JPEG previews
# rate-capped by the `radio_link` flow controller. The ground subscribes to nothing else, so nothing
# else crosses the link. Sensors here are the live simulator (a camera/IMU driver replaces it).
#   flexstereo launch bringup/onboard.yaml --arg prior=/abs/prior.yaml --arg sensor=/abs/sensor.yaml
#     [--arg participant=flexstereo_link_secure]   DDS-Security (qos/secure_qos.xml, docs/deployment.md)
#     [--arg sim_rate=0.5] [--arg duration=600] [--arg mode=auto]   filter mode (auto: from sensor.yaml imus)
#     [--arg filter_overlay=/abs/filter_imu.yaml]   the IMUs' figures (`flexstereo calib import-kalibr --imu`)
# Discovery Server instead of multicast: set ROS_DISCOVERY_SERVER=IP:PORT (docs/deployment.md).
qos: qos/flexstereo_qos.xml
qos_overlays: [qos/telemetry_qos.xml, qos/secure_qos.xml]
participant_profile: ${participant:-flexstereo_link}
namespace: /flexstereo
# Processes start 0.5 s apart: under DDS-Security, Fast DDS 2.9.1 can lose the handshake of two
# participants that discover a third at the same instant (docs/deployment.md).
start_interval_s: 0.5
topic_roles:
  /flexstereo/baseline: telemetry_state
  /flexstereo/depth/summary: telemetry_state
  /flexstereo/depth/preview/compressed: telemetry_preview
processes:
  - name: sensors
    components:
      - type: live_sim
        name: sim
        parameters:
          config: params/sim.yaml
          duration_s: ${duration:-600}
          rate: ${sim_rate:-0.5}      # simulated seconds per wall second: rendering pairs is costly
          min_subscribers: 2          # vision and depth
          shutdown_when_done: true
      - type: prior_publisher
        name: prior
        parameters: {prior: "${prior}", sensor: "${sensor}"}
  - name: estimation
    compute_threads: 1               # OpenCV single-threaded: less CPU, no later maps (docs/runtime.md)
    respawn: true
    respawn_delay_s: 0.1
    components:
      - {type: vision_pose, name: vision, parameters: {vision_file: params/vision.yaml}}
      - {type: baseline_filter, name: filter, parameters: {mode: "${mode:-auto}", ekf_file: params/filter.yaml,
                                                         ekf_overlays: ["${filter_overlay:-}"]}}
  - name: depth
    compute_threads: 1
    respawn: true
    respawn_delay_s: 0.1
    components:
      # preview_rate_hz: previews per second for the radio (0: one per pair); lower it on a thinner link.
      - {type: stereo_depth, name: depth, parameters: {depth_file: params/depth.yaml, publish_preview: true, preview_rate_hz: 0.0}}
