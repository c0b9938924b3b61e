# Everything on one onboard computer: sensors (here: a dataset replayed in real time), estimation and
# depth, each stage its own process; image pairs travel over shared memory (qos: image_pair).
#   flexstereo launch bringup/single_host.yaml --arg dataset=/abs/dir --arg prior=/abs/prior.yaml
# The dataset may be flexstereo's or a real EuRoC/ASL recording (one IMU for both cameras, lens distortion).
# Optional: --arg mode=M (filter mode; default auto: full with two IMUs, visual_prior with fewer),
# --arg rate=R (playback speed, default 1; 0 = as fast as the pair readers acknowledge) and
# --arg min_subscribers=N (readers of the pairs to wait for, default 2: vision and depth).
# --arg vision_nice=N (0..19, default 0): vision's thread yields the cores to depth and the filter
# (docs/runtime.md: real-time image -> depth p50 about 2 ms lower at 10; a replay at rate 0 then
# starves vision).
# --arg filter_overlay=/abs/FILE: filter parameters on top of params/filter.yaml, e.g. the
# filter_imu.yaml of `flexstereo calib import-kalibr` (the IMU's noise densities and rate).
qos: qos/flexstereo_qos.xml
namespace: /flexstereo
processes:
  - name: sensors
    components:
      - type: dataset_player
        name: player
        parameters: {dataset: "${dataset}", rate: ${rate:-1.0}, min_subscribers: ${min_subscribers:-2}, start_delay_s: 2.0}
      - type: prior_publisher
        name: prior
        parameters: {prior: "${prior}", dataset: "${dataset}"}
  - name: estimation
    compute_threads: 1               # OpenCV single-threaded: less CPU, no later maps (docs/runtime.md)
    respawn: true
    components:
      - {type: vision_pose, name: vision, nice: ${vision_nice:-0}, parameters: {vision_file: params/vision.yaml}}
      - {type: baseline_filter, name: filter, parameters: {mode: "${mode:-auto}", ekf_file: params/filter.yaml,
                                                         ekf_overlays: ["${filter_overlay:-}"]}}
  - name: depth
    compute_threads: 1
    respawn: true
    components:
      - {type: stereo_depth, name: depth, parameters: {depth_file: params/depth.yaml, publish_preview: true, preview_rate_hz: 5.0}}
