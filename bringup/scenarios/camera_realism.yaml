# Wing-tip cameras as they are: unequal exposure (the right camera 30 % brighter, with a black level),
# vignetting, more sensor noise, and a barrel lens (radtan, the corners pulled in by ~17 %) that is
# rendered into both images and written to sensor.yaml, so the pipeline must undo it; and motion blur
# from each rig's true motion during a daylight exposure (5 ms, the right camera 6.5 ms: its 30 % more
# light is a longer exposure).
camera:
  gain: [1.0, 1.3]
  offset_grey: [0, 8]
  vignetting: 0.35
  exposure_s: [0.005, 0.0065]
  pixel_noise_sigma: 2
  distortion_model: radtan
  distortion_coefficients: [-0.28, 0.07, 0.0002, -0.0001, 0]
