# Everything on one onboard computer: sensors (here: a dataset replayed in real time), estimation and
# depth, each stage its own process; image pairs travel over shared memory (qos: image_pair).
#   flexstereo launch bringup/single_host.yaml --arg dataset=/abs/dir --arg prior=/abs/prior.yaml
qos: qos/flexstereo_qos.xml
namespace: /flexstereo
processes:
  - name: sensors
    components:
      - type: dataset_player
        name: player
        parameters: {dataset: "${dataset}", rate: 1.0, min_subscribers: 2, start_delay_s: 2.0}
      - type: prior_publisher
        name: prior
        parameters: {prior: "${prior}", sensor: "${dataset}/sensor.yaml"}
  - name: estimation
    respawn: true
    components:
      - {type: vision_pose, name: vision, parameters: {vision_file: params/vision.yaml}}
      - {type: baseline_filter, name: filter, parameters: {mode: full, ekf_file: params/filter.yaml}}
  - name: depth
    respawn: true
    components:
      - {type: stereo_depth, name: depth, parameters: {depth_file: params/depth.yaml, publish_preview: true}}
