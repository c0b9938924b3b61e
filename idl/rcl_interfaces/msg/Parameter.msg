# A parameter of a node: its name and value.

string name
ParameterValue value
