# Stamp (capture time of the data) and the coordinate frame the data is expressed in.
builtin_interfaces/Time stamp
string frame_id
