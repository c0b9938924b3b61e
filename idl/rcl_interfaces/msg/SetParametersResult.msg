# The outcome of setting one parameter; `reason` says why it was refused.

bool successful
string reason
