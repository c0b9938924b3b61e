# Stereo depth from two standard ROS 2 camera drivers (sensor_msgs/Image + CameraInfo per camera) and
# two IMU drivers (sensor_msgs/Imu on imu1, imu2): stereo_sync pairs the images into stereo/pair, then
# vision -> filter -> depth as in single_host.yaml. Camera intrinsics come from the camera_info topics;
# the prior file gives the wing model and the sensor file the camera-IMU extrinsics.
#   flexstereo launch bringup/ros_camera.yaml --arg prior=/abs/prior.yaml --arg sensor=/abs/sensor.yaml
#     [--arg mode=auto|full|visual_prior|...]   filter mode; auto = full with two IMUs, visual_prior with fewer
#     [--arg sync_file=/abs/sync.yaml]   topics, pairing policy and tolerance (default params/sync.yaml)
#     [--arg filter_overlay=/abs/filter_imu.yaml]   the IMUs' figures (`flexstereo calib import-kalibr --imu`)
#     [--arg qos_overlays=[/abs/profiles.xml] --arg participant=NAME]   another participant profile
qos: qos/flexstereo_qos.xml
qos_overlays: ${qos_overlays:-[]}
participant_profile: "${participant:-}"
namespace: /flexstereo
processes:
  - name: sensors
    components:
      - {type: stereo_sync, name: sync, parameters: {sync_file: "${sync_file:-params/sync.yaml}"}}
      - {type: prior_publisher, name: prior, parameters: {prior: "${prior}", sensor: "${sensor}"}}
  - name: estimation
    compute_threads: 1               # OpenCV single-threaded: less CPU, no later maps (docs/runtime.md)
    respawn: true
    components:
      - {type: vision_pose, name: vision, parameters: {vision_file: params/vision.yaml}}
      - {type: baseline_filter, name: filter, parameters: {mode: "${mode:-auto}", ekf_file: params/filter.yaml,
                                                         ekf_overlays: ["${filter_overlay:-}"]}}
  - name: depth
    compute_threads: 1
    respawn: true
    components:
      - {type: stereo_depth, name: depth, parameters: {depth_file: params/depth.yaml, publish_preview: true, preview_rate_hz: 5.0}}
