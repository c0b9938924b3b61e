#pragma once
#include <string>

namespace flexstereo {

/// The shortest text that reads back as exactly v ("0.4", not "0.40000000000000002"): what a person
/// would have written in a YAML file, with no loss on a round trip.
std::string yaml_number(double v);

}  // namespace flexstereo
