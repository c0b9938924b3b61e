# flexstereo depth stage (components/depth, docs/depth.md). Matcher keys follow stereo_image_proc.
stereo_algorithm: bm          # bm (paper: OpenCV StereoBM) | sgbm
prefilter_type: xsobel        # bm only: xsobel | normalized_response
prefilter_size: 9             # bm only, odd 5..255
prefilter_cap: 31             # 1..63
correlation_window_size: 13   # block size, odd (bm 5..255); with row_binning 2 it spans 13 columns x 26 image rows
min_disparity: 0              # px
disparity_range: 128          # px, multiple of 16 (paper overlap disparities 12..140)
texture_threshold: 80         # bm only (stereo_image_proc: 10; stricter: see docs/depth.md)
uniqueness_ratio: 35          # percent (stereo_image_proc: 15; 50 without row binning)
speckle_size: 200             # px, 0 disables (stereo_image_proc: 100)
speckle_range: 2              # px (stereo_image_proc: 4)
disp12_max_diff: 1            # px, -1 disables the left-right check
match_left_border: true       # also match the left disparity_range columns (pair padded with black; docs/depth.md)
match_brightness: true        # scale the rectified right image to the left's mean (unequal exposure or gain)
P1: 200                       # sgbm only
P2: 400                       # sgbm only
sgbm_mode: sgbm               # sgbm only: sgbm | hh | 3way

disparity_search:             # which disparities are searched at which resolution (docs/depth.md, "Disparity search")
  mode: adaptive              # adaptive: every pair, a quarter-resolution pass over the whole range finds the largest
                              #   disparity the scene has; the full-resolution pass searches up to it + range_margin_px
                              #   (0.58x bare StereoBM on flight pairs instead of 0.72x, the same coverage and Delta-z) |
                              #   full: all of [min_disparity, +disparity_range) at full resolution |
                              #   split: [min_disparity, split_disparity_px) at full resolution (far: precision),
                              #   the whole range at half resolution (near: 1/4 of the pixels); a pixel the half-
                              #   resolution pass puts at >= split_disparity_px takes it (never placed far)
  coarse_scale: 4             # adaptive: the coarse pass matches the pair shrunk this much in both directions
  coarse_window_size: 7       # adaptive: its BM window [coarse px] (28 image px)
  coarse_min_pixels: 8        # adaptive: coarse pixels (8 = 128 image px) that must reach a disparity to widen the range
  range_margin_px: 8          # adaptive: searched beyond the coarse pass's largest disparity [px]
  min_range_px: 32            # adaptive: never fewer disparities (multiple of 16)
  split_disparity_px: 32      # split: full-resolution range ends here (min_disparity + a multiple of 16)
  near_window_size: 9         # split: BM window at half resolution (odd; 9 ≈ 18 full-resolution px)
  near_texture_scale: 1.0     # split: half-resolution texture_threshold = this x texture_threshold
  far_agreement_px: 2.0       # split: a full-resolution disparity stands only where the half-resolution pass (whole
                              #   range) found one within this [px]: the far pass never sees near disparities, so a
                              #   near pixel can pass its uniqueness test on a wrong far minimum; < 0 switches it off
  fill_from_half: false       # split: pixels the full-resolution pass leaves invalid take a valid half-resolution disparity
  row_binning: 2              # 2: match rows averaged in pairs (the disparity is horizontal: its precision is kept, half
                              #   the pixels are matched; 0.70x bare StereoBM instead of 1.22x, Delta-z equal, Delta-# lower,
                              #   the same coverage on tuning flights; docs/depth.md "Row binning"); 1: every row
  near_ground:                # adaptive, row_binning 2: match every row while the ground is near (landing): binning
                              #   averages the block over 26 image rows, across which a near ground's disparity
                              #   changes too much (docs/depth.md "Near ground")
    enabled: true
    enter_spread_px: 2.0      # the coarse pass's disparity change across the binned block's rows above which the next
                              #   pairs match every row (about 26 x baseline / height: 3 m at 39 m over level ground)
    leave_spread_px: 1.8      # ... and below which they bin again
    window_size: 15           # the every-row block [px]
    uniqueness_ratio: 50      # the every-row uniqueness test [percent]

post_filter: none             # none | wls (SGBM + ximgproc WLS filter: bringup/params/depth_quality.yaml)

rectify_alpha: 0.5            # stereoRectify alpha: 0 = only valid pixels (zoom in), 1 = keep all, -1 = OpenCV;
                              #   0.5: about the raw focal length, twice the coverage of 0 (docs/depth.md)
rebuild_threshold_px: 0.1     # rebuild rectification maps when the pose moved this much (epipolar shift)
min_output_disparity_px: 0    # 0: every matched disparity, however far (the paper's dz and d#); > 0: none below it
rectify_map_tolerance_px: 0.025  # the maps are interpolated between exact nodes within this error (0: exact
                              #   at every pixel): below the remap tables' own 1/32 px step (docs/depth.md)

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
