# A dim day: both cameras expose for 15 ms (stamped at mid-exposure), so every image is blurred along
# its rig's true motion: several pixels in turns and gusts (docs/simulator.md).
camera:
  exposure_s: [0.015, 0.015]
