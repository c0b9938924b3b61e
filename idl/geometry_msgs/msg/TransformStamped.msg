# Transform from child_frame_id to header.frame_id (parent).
std_msgs/Header header
string child_frame_id
Transform transform
