# flexstereo sensor.yaml: cam0 = left (rig 1), cam1 = right (rig 2); poses T_a_b {p [m], q [w,x,y,z]}
cam0:
  camera_model: pinhole
  resolution: [720, 480]
  intrinsics: [500, 500, 359.5, 239.5]
  distortion_coefficients: [0, 0, 0, 0]
cam1:
  camera_model: pinhole
  resolution: [720, 480]
  intrinsics: [500, 500, 359.5, 239.5]
  distortion_coefficients: [0, 0, 0, 0]
T_i1_c1:
  p: [0, 0, 0]
  q: [-0.46390378825784945, 0.46390378825784945, -0.53366026200197481, 0.53366026200197481]
T_i2_c2:
  p: [0, 0, 0]
  q: [-0.53366026200197481, 0.53366026200197481, -0.46390378825784945, 0.46390378825784945]
T_i1_i2_nominal:
  p: [0, -3, 0]
  q: [1, 0, 0, 0]
