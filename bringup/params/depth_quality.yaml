# flexstereo depth stage, quality mode (docs/depth.md, "Quality mode"): SGBM (3-way) at half resolution,
# left and right views, OpenCV ximgproc's WLS disparity filter. Denser than depth.yaml (BM) at a similar
# cost; chosen on tuning flights 101/102. Keys as depth.yaml.
stereo_algorithm: sgbm        # bm (paper: OpenCV StereoBM) | sgbm
prefilter_type: xsobel        # bm only: xsobel | normalized_response
prefilter_size: 9             # bm only, odd 5..255
prefilter_cap: 31             # 1..63
correlation_window_size: 5    # block size, odd (SGBM: 5 with P1/P2 below, 1·25 / 32·25)
min_disparity: 0              # px
disparity_range: 128          # px, multiple of 16 (paper overlap disparities 12..140)
texture_threshold: 80         # bm only
uniqueness_ratio: 50          # percent; with post_filter wls the filter sets 0 (its confidence decides)
speckle_size: 200             # px; with post_filter wls the filter switches it off
speckle_range: 2              # px (stereo_image_proc: 4)
disp12_max_diff: 1            # px; with post_filter wls the filter checks left-right itself (lrc_threshold)
match_left_border: true       # also match the left disparity_range columns (pair padded with black; docs/depth.md)
match_brightness: true        # scale the rectified right image to the left's mean (unequal exposure or gain)
P1: 25                        # sgbm only; 200 (8·25, OpenCV's sample) pulls sloping ground's disparity 0.2 px
                              #   toward the terrain above it (docs/depth.md, "Quality mode")
P2: 800                       # sgbm only
sgbm_mode: 3way               # sgbm only: sgbm | hh | 3way (3way: parallel, the fastest)

disparity_search:
  mode: full                  # post_filter wls matches the whole range (docs/depth.md)

post_filter: wls              # none | wls: ximgproc DisparityWLSFilter on left + right disparities
wls:
  lambda: 200.0               # smoothness; 8000 (OpenCV's default) over-smooths terrain: 5.3 % vs 2.2 % mean |dz|/z on flight 101
  sigma_color: 1.5            # edge sensitivity to the rectified left image (guide)
  lrc_threshold: 24           # left-right consistency of the confidence [1/16 px]
  match_scale: 2              # match and filter at half resolution (1: full, ~8x the cost)
  support_window_px: 9        # mean confidence over this window (match resolution, odd) ...
  min_support: 0.5            # ... below this fraction: invalid (not interpolated into sky or occlusions)

rectify_alpha: 0.5            # stereoRectify alpha: 0 = only valid pixels (zoom in), 1 = keep all, -1 = OpenCV;
                              #   0.5: about the raw focal length, twice the coverage of 0 (docs/depth.md)
rebuild_threshold_px: 0.1     # rebuild rectification maps when the pose moved this much (epipolar shift)
min_output_disparity_px: 4.5  # no depth below this disparity: beyond f·b/4.5 (≈ 330 m on the wing) the matcher's
                              #   0.2–0.3 px disparity error is > 5 % of the depth (docs/depth.md, "Quality mode")

outputs:
  disparity: true             # stereo_msgs/DisparityImage
  point_cloud: false          # sensor_msgs/PointCloud2 (xyz float32, c1)
  obstacle: true              # nearest-obstacle summary for the flight controller
  preview: true               # colour-mapped inverse depth for the ground station

preview:
  min_depth_m: 5.0
  max_depth_m: 500.0

obstacle:
  roi_width_fraction: 0.5     # central ROI of the left image
  roi_height_fraction: 0.5
  nearest_percentile: 0.02    # robust nearest depth
  min_valid_fraction: 0.05    # summary invalid below this ROI coverage
  sample_stride: 2
