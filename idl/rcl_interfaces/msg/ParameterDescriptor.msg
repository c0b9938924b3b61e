# What a parameter is: name, type (a ParameterType code), meaning and constraints.

string name
uint8 type
string description

# Constraints in words, beyond the ranges below.
string additional_constraints

# Cannot be changed after the node declared it.
bool read_only false

# May change its type when set.
bool dynamic_typing false

# At most one of the two, matching the type.
FloatingPointRange[<=1] floating_point_range
IntegerRange[<=1] integer_range
