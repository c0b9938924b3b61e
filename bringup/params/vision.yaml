# Vision relative-pose stage (docs/vision.md explains every key). Angles in radians.
vision:
  features:
    type: orb                  # orb | sift | akaze (SURF is not in Debian's OpenCV)
    max_features: 1000         # per image; fewer (600) lose accuracy on the weak yaw axis (docs/vision.md)
    orb_scale_factor: 1.2
    orb_levels: 1              # same range in both views: one scale, the finest (docs/vision.md); 2+ for
                               #   cameras of different focal lengths
    orb_fast_threshold: 20     # on the equalised image
    orb_patch_size: 31
    sift_contrast_threshold: 0.04
    akaze_threshold: 0.001
    clahe_tiles: 4             # local histogram equalisation before detection (0 = off): evens out vignetting and gain
    clahe_clip_limit: 2.0      #   differences between the cameras (docs/vision.md)
  matching:
    matcher: bruteforce        # bruteforce (Hamming / L2) | flann (LSH / KD-tree)
    ratio: 0.8                 # Lowe ratio test
    cross_check: true          # mutual best matches only
    prior_band: true           # drop matches outside the prior's epipolar band
    prior_band_k: 4.0          # band half-width in prior sigmas; must be >= gate.k
    guided: true               # compare descriptors only inside the prior's epipolar band (no brute force)
    guided_margin: 1.5         # candidate band = this x the band at infinity (finite depth widens it)
    guided_cell_px: 24.0       # grid cell of the candidate search [px of camera 2]
    guided_max_parallax_rad: 0.35  # candidates at most this angle from the point at infinity: nothing nearer
                               #   than about baseline / 0.35 is matched (.inf: the whole line; docs/vision.md)
    subpixel: true             # refine each match in the right image to subpixel (Lucas-Kanade)
    subpixel_window_px: 11     # LK window, odd
    subpixel_derotate: true    # LK against the right image turned into the left camera's orientation (prior)
    subpixel_max_shift_px: 2.0 # a refinement moving the match further drops it
  ransac:
    solver: opengv             # opengv (Nister 5-point) | opencv (findEssentialMat + recoverPose)
    opencv_usac: true          # opencv solver: USAC_ACCURATE instead of RANSAC
    threshold_rad: 0.003       # inlier threshold (1.5 px at f = 500 px)
    max_iterations: 500
    confidence: 0.999
    seed: 0                    # >= 0: every pair reseeded with it, so a replay reproduces the flight; -1: time-seeded
  refine:
    enabled: true              # Gauss-Newton on the Sampson angular error
    max_iterations: 10
    huber_rad: 0.0015
    prior_start: true          # also refine from the prior mean (resolves the planar two-fold ambiguity)
    ambiguity_tolerance: 10.0  # RANSAC's branch wins only if its score is lower by > this x residual variance
    small_sample_inliers: 20.0 # covariance x (1 + this / inliers)
    covariance_inflation: 4.5  # chi^2-calibrated on flexstereo_sim frames (docs/vision.md)
    scale_variance_factor: 10000.0  # along-baseline variance = this x prior variance (no scale from vision)
    rotation_sigma_floor_rad: 0.0   # added in quadrature to each rotation axis (model error)
    lens_error_fraction: 0.08  # a match's bearing noise grows by this x the angle the lens model bends its
                               #   rays there: a calibration is least sure where it corrects most (docs/vision.md)
    keypoint_sigma_px: 0.5     # the keypoint noise that lens error is weighed against
    lens_systematic_fraction: 0.02  # each camera's lens model may be off by this share of its bend, the same
                               #   everywhere: widens the covariance by the pose error that causes (docs/vision.md)
  quality:
    min_features: 80
    min_matches: 40
    min_inliers: 30
    min_inlier_ratio: 0.3
    max_rotation_sigma_rad: 0.02 # best-observed axis; beyond it: degenerate
    max_direction_sigma_rad: 0.5 # best-observed axis; beyond it: degenerate
    min_cheirality_ratio: 0.6
    min_parallax_ratio: 5.0    # median parallax / residual sigma; below it the direction is unobservable
  gate:
    k: 4.0                     # rotation axes (all axes unless per_block); paper: 2, which rejects true gusts
    mode: innovation           # innovation: delta^2/(Sigma_c+Sigma_v) ; prior: delta^2/Sigma_c
    per_block: true            # rotation (k) and translation direction (direction_nis) gated separately
    direction_nis: 8.0         # per_block: position NIS (3 dof) against the position the rotation implies
                               #   beyond this (chi^2(3) 95.4 %, as 2 sigma) -> rotation only
    max_dropped_rotation_axes: 1  # per_block: rotation axes beyond k left to the prior (others measured); 0: reject the pair
    rotation_only: true        # unobservable direction (parallax, cheirality): publish the rotation only
    rotation_only_direction_sigma_rad: 1.0  # direction sigma of a rotation-only result (= no information)
    # Matched to the day (docs/vision.md): the gate, the band and the fusion use alpha x the calm-day
    # prior, alpha averaged from every good solution's deviation (gate passed or not).
    adapt_time_s: 3.0          # alpha falls over this time (0: off, the calibration flight's prior always)
    adapt_attack_time_s: 0.5   # and rises over this one
    adapt_sample_clip: 64.0    # one solution counts as at most this x the calm-day variance (so alpha <= it)
