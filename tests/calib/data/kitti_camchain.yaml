# KITTI raw 2011_09_26 grey cameras 00/01 as a camera-only Kalibr camchain.yaml (no IMU):
# T_cn_cnm1 = [R_01 | T_01] of calib_cam_to_cam.txt (x_cam1 = R_01 x_cam0 + T_01).
cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.3728755, 0.2037299, 0.002219027, 0.001383707, -0.07233722]
  distortion_model: radtan
  intrinsics: [984.2439, 980.8141, 690.0, 233.1966]
  resolution: [1392, 512]
  rostopic: /kitti/camera_gray_left/image_raw
cam1:
  T_cn_cnm1:
  - [0.9993513, 0.01860866, -0.03083487, -0.537]
  - [-0.01887662, 0.9997863, -0.008421873, 0.004822061]
  - [0.03067156, 0.008998467, 0.999489, -0.01252488]
  - [0, 0, 0, 1]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.3644661, 0.1790019, 0.001148107, -0.0006298563, -0.05314062]
  distortion_model: radtan
  intrinsics: [989.5267, 987.8386, 702.0, 245.559]
  resolution: [1392, 512]
  rostopic: /kitti/camera_gray_right/image_raw
