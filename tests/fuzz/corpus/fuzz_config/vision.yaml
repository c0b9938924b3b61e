# Vision relative-pose stage (docs/vision.md explains every key). Angles in radians.
vision:
  features:
    type: orb                  # orb | sift | akaze (SURF is not in Debian's OpenCV)
    max_features: 1000         # per image; ORB(1000) keeps detect+match inside the 30 ms budget
    orb_scale_factor: 1.2
    orb_levels: 4              # same range in both views: few scales needed (and faster)
    orb_fast_threshold: 12
    orb_patch_size: 31
    sift_contrast_threshold: 0.04
    akaze_threshold: 0.001
  matching:
    matcher: bruteforce        # bruteforce (Hamming / L2) | flann (LSH / KD-tree)
    ratio: 0.8                 # Lowe ratio test
    cross_check: true          # mutual best matches only
    prior_band: true           # drop matches outside the prior's epipolar band
    prior_band_k: 3.0          # band half-width in prior sigmas; must be >= gate.k
  ransac:
    solver: opengv             # opengv (Nister 5-point) | opencv (findEssentialMat + recoverPose)
    opencv_usac: true          # opencv solver: USAC_ACCURATE instead of RANSAC
    threshold_rad: 0.003       # inlier threshold (1.5 px at f = 500 px)
    max_iterations: 500
    confidence: 0.999
    seed: -1                   # -1: time-seeded; >= 0: reproducible
  refine:
    enabled: true              # Gauss-Newton on the Sampson angular error
    max_iterations: 10
    huber_rad: 0.0015
    prior_start: true          # also refine from the prior mean (resolves the planar two-fold ambiguity)
    ambiguity_tolerance: 10.0  # RANSAC's branch wins only if its score is lower by > this x residual variance
    small_sample_inliers: 20.0 # covariance x (1 + this / inliers)
    covariance_inflation: 4.5  # chi^2-calibrated on flexstereo_sim frames (docs/vision.md)
    scale_variance_factor: 10000.0  # along-baseline variance = this x prior variance (no scale from vision)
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
    k: 2.0                     # paper: reject beyond 2 sigma on any axis
    mode: innovation           # innovation: delta^2/(Sigma_c+Sigma_v) ; prior: delta^2/Sigma_c
