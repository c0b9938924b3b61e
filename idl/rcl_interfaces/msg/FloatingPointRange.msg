# The allowed values of a double parameter: from_value to to_value inclusive; step 0 means any value in
# between, else only from_value + k * step (and to_value).

float64 from_value
float64 to_value
float64 step
