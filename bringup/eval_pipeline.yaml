# The main job's pipeline: a dataset replayed over DDS through every stage, with the filter running the
# paper's four configurations (and the IMU-only one) side by side. What the stages publish (every
# configuration's estimate, the depth maps and summaries, vision's measurements, /diagnostics) is recorded
# to one MCAP, which `flexstereo eval --dataset DIR --mcap FILE` scores.
#   flexstereo launch bringup/eval_pipeline.yaml --arg dataset=/abs/dir --arg prior=/abs/prior.yaml \
#                                              --arg out=/abs/flight.mcap [--arg points=true]
#                                              [--arg filter_overlay=/abs/filter_overlay.yaml]
# filter_overlay: filter parameters on top of params/filter.yaml for every configuration, e.g. the IMU
# figures of a Kalibr import or `imu: {noise_scale: k}` for a noisier IMU (scripts/run-noise-sweep.sh).
# vision_file / ekf_file / depth_file: other parameter files of those stages.
# The offline run (what `flexstereo eval` without --mcap launches): every component in one process, the
# player in lockstep with them and every component on its /clock, so the run is a function of the flight
# and as fast as the components take it (docs/evaluation.md):
#   flexstereo launch bringup/eval_pipeline.yaml --single-process --arg lockstep=true ...
# Relative paths below are relative to this file; pass absolute paths as args.
qos: qos/flexstereo_qos.xml
namespace: /flexstereo
use_sim_time: ${lockstep:-false}
participant_profile: "${participant_profile:-}"  # flexstereo_participant_isolated for the offline run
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
          lockstep: ${lockstep:-false}
      - type: prior_publisher
        name: prior
        parameters: {prior: "${prior}", dataset: "${dataset}"}
  - name: estimation
    compute_threads: 1               # OpenCV single-threaded: less CPU, no later maps (docs/runtime.md)
    components:
      - type: vision_pose
        name: vision
        parameters: {vision_file: "${vision_file:-params/vision.yaml}"}
      - type: baseline_filter
        name: filter_full          # the estimate the depth stage uses: /flexstereo/baseline
        parameters: {mode: full, ekf_file: "${ekf_file:-params/filter.yaml}", ekf_overlays: ["${filter_overlay:-}"]}
      - type: baseline_filter
        name: filter_imu_prior
        parameters: {mode: imu_prior, ekf_file: "${ekf_file:-params/filter.yaml}", ekf_overlays: ["${filter_overlay:-}"], publish_tf: false,
                     remap: {baseline: imu_prior/baseline}}
      - type: baseline_filter
        name: filter_visual_prior
        parameters: {mode: visual_prior, ekf_file: "${ekf_file:-params/filter.yaml}", ekf_overlays: ["${filter_overlay:-}"], publish_tf: false,
                     remap: {baseline: visual_prior/baseline}}
      - type: baseline_filter
        name: filter_imu_only      # no prior, no vision: the paper's diverging baseline
        parameters: {mode: imu_only, ekf_file: "${ekf_file:-params/filter.yaml}", ekf_overlays: ["${filter_overlay:-}"], publish_tf: false,
                     remap: {baseline: imu_only/baseline}}
      - type: baseline_filter
        name: filter_fixed
        parameters: {mode: fixed, ekf_file: "${ekf_file:-params/filter.yaml}", ekf_overlays: ["${filter_overlay:-}"], publish_tf: false,
                     remap: {baseline: fixed/baseline}}
  - name: depth
    compute_threads: 1
    components:
      - type: stereo_depth
        name: depth
        parameters: {depth_file: "${depth_file:-params/depth.yaml}", publish_preview: true, publish_point_cloud: ${points:-false}}
  - name: recorder
    components:
      - type: mcap_recorder
        name: recorder
        parameters:
          out: "${out}"
          topics:
            baseline: flexstereo_msgs/msg/BaselineEstimate
            imu_prior/baseline: flexstereo_msgs/msg/BaselineEstimate
            visual_prior/baseline: flexstereo_msgs/msg/BaselineEstimate
            fixed/baseline: flexstereo_msgs/msg/BaselineEstimate
            imu_only/baseline: flexstereo_msgs/msg/BaselineEstimate
            depth/image: sensor_msgs/msg/Image
            depth/summary: flexstereo_msgs/msg/DepthSummary
            vision/relative_pose: flexstereo_msgs/msg/VisualRelativePose
            /diagnostics: diagnostic_msgs/msg/DiagnosticArray
          roles: {depth/image: image}
          compression: lz4     # the cheapest codec on the cores the pipeline shares (a 40 s flight: ~180 MB)
