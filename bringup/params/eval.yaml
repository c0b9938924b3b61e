# flexstereo evaluation (components/eval, docs/evaluation.md): `flexstereo eval`.
frames_step: 10               # depth maps D(T), D(T^), D(T_mu) on every Nth frame (1 = every frame)
max_depth_frames: 0           # cap on depth-evaluated frames (0 = no cap)
depth_configs: [fixed, visual_prior, imu_prior, full]
write_depth_maps: true        # float TIFFs of every evaluated frame (false: only the triptych frames)
triptych_frames: 3            # worst / median / best fixed-baseline completeness
make_plots: true              # tools/plot_eval.py with /usr/bin/python3 + matplotlib
python: /usr/bin/python3
min_true_sigma_rot_rad: 1.0e-4  # NRMSE: floors of the normalising sigma (docs/evaluation.md)
min_true_sigma_pos_m: 1.0e-4
preview:                      # colour range of the triptych (log depth)
  min_depth_m: 10.0
  max_depth_m: 400.0
coverage:                     # depth coverage over the pixels that can have depth (docs/evaluation.md)
  bands_m: [50.0, 150.0]      # upper edges of the near and middle bands of rendered depth
  occlusion_tolerance: 0.01   # a point this much (relative) behind the right camera's nearest is occluded
depth_params: depth.yaml      # the depth stage used for every map (relative to this file)
recording:                    # flexstereo eval --mcap: the recording of bringup/eval_pipeline.yaml
  depth_image_topic: /flexstereo/depth/image
  depth_config: full          # the estimate the depth component rectifies with (its `baseline` input)
