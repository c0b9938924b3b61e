# flexstereo depth stage, best mode on real street/garden stereo (`flexstereo realdata`, docs/real-data.md).
# Same keys as depth.yaml (each key is documented there). Chosen on the shared KITTI raw pairs that have a
# Velodyne scan (docs/real-data.md, "How the best mode was chosen"): SGBM in full 8-path mode, a stronger
# smoothness penalty P2 than OpenCV's recipe (32·5² = 800) for the road and walls, a looser uniqueness
# than depth.yaml (sky and featureless far range matter less at 5-40 m) and a strict speckle range.
stereo_algorithm: sgbm
prefilter_cap: 63             # as OpenCV's stereo_match sample
correlation_window_size: 5
min_disparity: 0
disparity_range: 128          # KITTI: 5 m is ~105 px at the rectified f ~ 980 px, b = 0.537 m
uniqueness_ratio: 8
speckle_size: 100
speckle_range: 2
disp12_max_diff: 1
match_left_border: true
P1: 200                       # 8·5²
P2: 2400                      # 3 × OpenCV's 32·5²
sgbm_mode: hh                 # full 8-path SGBM

rectify_alpha: 0.5
rebuild_threshold_px: 0.1

outputs:
  disparity: true
  point_cloud: false
  obstacle: true
  preview: false
