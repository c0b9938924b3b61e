# A signed time span: sec may be negative, nanosec is always in [0, 1e9).
int32 sec
uint32 nanosec
