# Test scenario (overlay on bringup/params/sim.yaml): 360x240 cameras with the same field of view, so
# a short flight renders and runs through the pipeline in seconds on a shared machine.
camera:
  width: 360
  height: 240
  focal_px: 250.0
