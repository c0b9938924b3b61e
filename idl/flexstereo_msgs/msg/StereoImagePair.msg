# A synchronized stereo pair: both images, both capture stamps and both calibrations in one sample,
# so consumers never re-pair left and right. Left = camera 1 (rig i1), right = camera 2 (rig i2).
std_msgs/Header header              # stamp = pair time (left capture); frame_id = left optical frame (c1)
builtin_interfaces/Time stamp_left  # capture time of the left image
builtin_interfaces/Time stamp_right # capture time of the right image
sensor_msgs/Image left              # header.frame_id = c1 optical frame
sensor_msgs/Image right             # header.frame_id = c2 optical frame
sensor_msgs/CameraInfo left_info
sensor_msgs/CameraInfo right_info
