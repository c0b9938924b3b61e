# KITTI raw 2011_09_26 grey cameras 00/01 and the OXTS IMU, re-expressed in Kalibr's camchain-imucam
# layout from calib_cam_to_cam.txt (K_0x, D_0x, S_0x, R_01/T_01), calib_velo_to_cam.txt and
# calib_imu_to_velo.txt: T_cam0_imu = T_cam0_velo * T_velo_imu, T_cam1_imu = T_cn_cnm1 * T_cam0_imu.
# KITTI's plumb_bob has a k3, kept as a fifth radtan coefficient (Kalibr itself writes four).
cam0:
  T_cam_imu:
  - [0.008317858904, -0.999864653702, 0.014190685667, -0.329215773857]
  - [0.012777698923, -0.014083738773, -0.999819239797, 0.711581353599]
  - [0.999883767619, 0.008497678939, 0.012658822787, -1.089782651898]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [1]
  timeshift_cam_imu: 0.0
  camera_model: pinhole
  distortion_coeffs: [-0.3728755, 0.2037299, 0.002219027, 0.001383707, -0.07233722]
  distortion_model: radtan
  intrinsics: [984.2439, 980.8141, 690.0, 233.1966]
  resolution: [1392, 512]
  rostopic: /kitti/camera_gray_left/image_raw
cam1:
  T_cam_imu:
  - [-0.022281047026, -0.999740145833, -0.004814149281, -0.819157329713]
  - [0.004197061161, 0.004721769668, -0.999980061604, 0.731643841817]
  - [0.999742928424, -0.022300804152, 0.00409076416, -1.105445072995]
  - [0.0, 0.0, 0.0, 1.0]
  T_cn_cnm1:
  - [0.9993513, 0.01860866, -0.03083487, -0.537]
  - [-0.01887662, 0.9997863, -0.008421873, 0.004822061]
  - [0.03067156, 0.008998467, 0.999489, -0.01252488]
  - [0, 0, 0, 1]
  cam_overlaps: [0]
  timeshift_cam_imu: 0.0
  camera_model: pinhole
  distortion_coeffs: [-0.3644661, 0.1790019, 0.001148107, -0.0006298563, -0.05314062]
  distortion_model: radtan
  intrinsics: [989.5267, 987.8386, 702.0, 245.559]
  resolution: [1392, 512]
  rostopic: /kitti/camera_gray_right/image_raw
