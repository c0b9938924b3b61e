# Quality of one depth map and the nearest obstacle in it (left camera c1, depth along the optical z).
std_msgs/Header header                     # stamp = capture stamp of the pair; frame_id = "c1"
bool valid                                 # false: no usable depth (then the values below are undefined)
float32 nearest_depth_m                    # smallest robust depth in the ROI [m]
float32 nearest_bearing_azimuth_rad        # bearing of the nearest point: atan2(x, z) in c1 [rad]
float32 nearest_bearing_elevation_rad      # atan2(-y, hypot(x, z)) in c1, positive up [rad]
float32 median_depth_m                     # median of the valid depths [m]
float32 valid_fraction                     # valid pixels / all pixels, in [0, 1]
float32 roi_valid_fraction                 # valid pixels / pixels, inside roi, in [0, 1]
sensor_msgs/RegionOfInterest roi           # region the obstacle search looked at (left image pixels)
uint32 frame_seq                           # sequence number of the depth frame
float32 processing_ms                      # time spent computing this depth map [ms]
