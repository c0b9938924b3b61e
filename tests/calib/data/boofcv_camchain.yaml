# BoofCV Bumblebee2 stereo calibration (calibration/stereo.yaml) re-expressed as a camera-only Kalibr
# camchain.yaml: T_cn_cnm1 = T_right_left = rightToLeft^-1 (rightToLeft maps right into left, mm -> m).
cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.3625365821238732, 0.17532754393079863, 0.0, 0.0]
  distortion_model: radtan
  intrinsics: [524.6141554796689, 526.9202267407102, 312.4508572809385, 247.40163214599613]
  resolution: [640, 480]
  rostopic: /bumblebee2/left/image_raw
cam1:
  T_cn_cnm1:
  - [0.999969475704, 0.002144760822, -0.007513165844, -0.120048877401]
  - [-0.002167658917, 0.999993027027, -0.003040913012, -0.000640004022]
  - [0.007506591424, 0.003057106171, 0.999967152054, 1.1065362e-05]
  - [0, 0, 0, 1]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.35299970494414057, 0.16297446727663975, 0.0, 0.0]
  distortion_model: radtan
  intrinsics: [526.437309515818, 528.6524795626539, 318.40405668073225, 245.93504188705572]
  resolution: [640, 480]
  rostopic: /bumblebee2/right/image_raw
