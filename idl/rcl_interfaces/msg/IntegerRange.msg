# The allowed values of an integer parameter: from_value to to_value inclusive; step 0 means any value
# in between, else only from_value + k * step (and to_value).

int64 from_value
int64 to_value
uint64 step
