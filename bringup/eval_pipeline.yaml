# The main job's pipeline: a dataset replayed over DDS through every stage, with the filter running the
# paper's four configurations (and the IMU-only one) side by side; the estimates are recorded for
# `flexstereo eval`.
#   flexstereo launch bringup/eval_pipeline.yaml --arg dataset=/abs/dir --arg prior=/abs/prior.yaml \
#                                              --arg out=/abs/estimates
# Relative paths below are relative to this file; pass absolute paths as args.
qos: qos/flexstereo_qos.xml
namespace: /flexstereo
processes:
  - name: sensors
    components:
      - type: dataset_player
        name: player
        parameters:
          dataset: "${dataset}"
          rate: ${rate:-1.0}     # 1 = real time; slower gives a loaded machine headroom
          min_subscribers: 2     # vision and depth read the pairs
          start_delay_s: 3.0     # lets the filters and the recorder match as well
      - type: prior_publisher
        name: prior
        parameters: {prior: "${prior}", sensor: "${dataset}/sensor.yaml"}
  - name: estimation
    components:
      - type: vision_pose
        name: vision
        parameters: {vision_file: params/vision.yaml}
      - type: baseline_filter
        name: filter_full          # the estimate the depth stage uses: /flexstereo/baseline
        parameters: {mode: full, ekf_file: params/filter.yaml}
      - type: baseline_filter
        name: filter_imu_prior
        parameters: {mode: imu_prior, ekf_file: params/filter.yaml, publish_tf: false,
                     remap: {baseline: imu_prior/baseline}}
      - type: baseline_filter
        name: filter_visual_prior
        parameters: {mode: visual_prior, ekf_file: params/filter.yaml, publish_tf: false,
                     remap: {baseline: visual_prior/baseline}}
      - type: baseline_filter
        name: filter_imu_only      # no prior, no vision: the paper's diverging baseline
        parameters: {mode: imu_only, ekf_file: params/filter.yaml, publish_tf: false,
                     remap: {baseline: imu_only/baseline}}
      - type: baseline_filter
        name: filter_fixed
        parameters: {mode: fixed, ekf_file: params/filter.yaml, publish_tf: false,
                     remap: {baseline: fixed/baseline}}
  - name: depth
    components:
      - type: stereo_depth
        name: depth
        parameters: {depth_file: params/depth.yaml, publish_preview: true}
  - name: recorder
    components:
      - type: estimate_recorder
        name: recorder
        parameters:
          out_dir: "${out}"
          topics: {full: baseline, imu_prior: imu_prior/baseline, visual_prior: visual_prior/baseline,
                   fixed: fixed/baseline, imu_only: imu_only/baseline}
