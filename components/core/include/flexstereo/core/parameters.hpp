#pragma once
// Live parameters, as a ROS 2 node has them: a component declares the parameters that may change while
// it runs, each with a descriptor (type, description, range like rcl_interfaces/ParameterDescriptor's
// floating_point_range / integer_range, read_only) and a function that applies a validated value. The
// ParameterServer serves the node's ~/get_parameters, ~/set_parameters, ~/set_parameters_atomically,
// ~/list_parameters, ~/describe_parameters and ~/get_parameter_types, so `ros2 param get/set/list/
// describe` work. Requests run on the component's executor, so `apply` changes the component's state
// between its other callbacks. A value of the wrong type, out of range, for an unknown or read-only
// parameter, or refused by `apply`, is answered with SetParametersResult{successful: false, reason}
// and changes nothing. Types as ROS 2 parses them: `ros2 param set ... 2` is an integer, `2.0` a double.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/services.hpp"

namespace flexstereo::core {

using ParameterValue = std::variant<bool, int64_t, double, std::string>;

struct FloatRange {
  double from = 0.0, to = 0.0, step = 0.0;  // inclusive; step 0: any value in between
};
struct IntRange {
  int64_t from = 0, to = 0;
  uint64_t step = 0;
};

struct ParameterSpec {
  std::string name;  // ROS 2 style: lower_snake_case, '.' separates groups (matcher.uniqueness_ratio)
  ParameterValue value;  // the current value; its alternative is the parameter's type
  std::string description;
  std::string additional_constraints;  // constraints the ranges cannot say, in words
  bool read_only = false;
  std::optional<FloatRange> float_range;  // double parameters only
  std::optional<IntRange> int_range;      // integer parameters only
  /// Applies a value that passed the checks; returns "" when applied, else why it was refused (the
  /// parameter then keeps its value). Runs on the component's executor.
  std::function<std::string(const ParameterValue&)> apply;
};

/// rcl_interfaces type code (ParameterType) of a value.
uint8_t parameter_type(const ParameterValue& v);
const char* parameter_type_name(uint8_t type);  // "double", "integer", ...
/// Why `v` is not acceptable for `spec` (type, read_only, range, step); "" if it is.
std::string check_parameter(const ParameterSpec& spec, const ParameterValue& v);
/// rcl_interfaces ParameterValue <-> ours; from_msg: nullopt for a type we do not support (arrays).
msg::ParameterValue to_msg(const ParameterValue& v);
std::optional<ParameterValue> from_msg(const msg::ParameterValue& m);
std::string to_string(const ParameterValue& v);

class ParameterServer {
 public:
  explicit ParameterServer(Context& ctx);
  ParameterServer(const ParameterServer&) = delete;
  ParameterServer& operator=(const ParameterServer&) = delete;

  /// Throws std::invalid_argument for a duplicate name, a range on the wrong type or an initial value
  /// that fails its own checks (a programming error, found at start).
  void declare(ParameterSpec spec);
  void declare_double(const std::string& name, double value, const std::string& description, FloatRange range,
                      std::function<std::string(double)> apply);
  void declare_int(const std::string& name, int64_t value, const std::string& description, IntRange range,
                   std::function<std::string(int64_t)> apply);
  void declare_bool(const std::string& name, bool value, const std::string& description,
                    std::function<std::string(bool)> apply);
  /// A value shown but never changed at run time (`use_sim_time`, settings that need a restart).
  void declare_read_only(const std::string& name, ParameterValue value, const std::string& description);

  std::optional<ParameterValue> get(const std::string& name) const;
  /// set_parameters for one parameter (what the service does; in-process callers may use it directly,
  /// on the executor).
  msg::SetParametersResult set(const std::string& name, const msg::ParameterValue& value);
  /// Every name, sorted.
  std::vector<std::string> names() const;
  msg::ParameterDescriptor describe(const std::string& name) const;
  uint64_t changes() const { return changes_; }

 private:
  msg::SetParametersResult refused(const std::string& why) const;
  void serve();

  Context& ctx_;
  std::map<std::string, ParameterSpec> params_;
  uint64_t changes_ = 0;
  std::unique_ptr<ServiceServer<srv::GetParameters>> get_srv_;
  std::unique_ptr<ServiceServer<srv::SetParameters>> set_srv_;
  std::unique_ptr<ServiceServer<srv::SetParametersAtomically>> set_atomic_srv_;
  std::unique_ptr<ServiceServer<srv::ListParameters>> list_srv_;
  std::unique_ptr<ServiceServer<srv::DescribeParameters>> describe_srv_;
  std::unique_ptr<ServiceServer<srv::GetParameterTypes>> types_srv_;
};

}  // namespace flexstereo::core
