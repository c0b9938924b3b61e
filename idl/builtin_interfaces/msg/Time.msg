# Time since an epoch (ROS: system or simulated clock).
int32 sec
uint32 nanosec
