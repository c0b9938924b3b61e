# flexstereo stereo synchronizer (components/sync, docs/sync.md): the `sync_file` of a stereo_sync
# component. Pairs the images of two ROS 2 cameras by stamp and publishes them as one StereoImagePair.
policy: approximate      # exact (equal stamps only) | approximate (closest within tolerance_s)
tolerance_s: 0.001       # approximate: largest |t_left - t_right| of a pair, s, in (0, 1]; ignored by exact.
                         # Keep it below half the frame period, and no larger than vision's and depth's
                         # max_stamp_skew_s (1 ms), which reject pairs further apart.
queue_size: 8            # frames kept per camera while waiting for a partner (1..1000); beyond, the oldest
                         # is dropped and counted unpaired
mono16_max_value: 65535  # mono16 input: the value that maps to 255 (4095 for 12-bit data), 1..65535

# Input topics (relative to the namespace, or absolute like /camera/left/image_raw). Read with
# sensor-data QoS (QoS role `camera`: best effort, so both best-effort and reliable drivers match).
topics:
  left_image: left/image_raw           # sensor_msgs/Image of camera 1 (c1, rig i1)
  left_camera_info: left/camera_info   # sensor_msgs/CameraInfo of camera 1
  right_image: right/image_raw         # camera 2 (c2, rig i2)
  right_camera_info: right/camera_info
