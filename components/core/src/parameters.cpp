#include "flexstereo/core/parameters.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace flexstereo::core {

namespace pt = msg::ParameterType;

uint8_t parameter_type(const ParameterValue& v) {
  switch (v.index()) {
    case 0: return pt::PARAMETER_BOOL;
    case 1: return pt::PARAMETER_INTEGER;
    case 2: return pt::PARAMETER_DOUBLE;
    default: return pt::PARAMETER_STRING;
  }
}

const char* parameter_type_name(uint8_t type) {
  switch (type) {
    case pt::PARAMETER_NOT_SET: return "not set";
    case pt::PARAMETER_BOOL: return "bool";
    case pt::PARAMETER_INTEGER: return "integer";
    case pt::PARAMETER_DOUBLE: return "double";
    case pt::PARAMETER_STRING: return "string";
    case pt::PARAMETER_BYTE_ARRAY: return "byte array";
    case pt::PARAMETER_BOOL_ARRAY: return "bool array";
    case pt::PARAMETER_INTEGER_ARRAY: return "integer array";
    case pt::PARAMETER_DOUBLE_ARRAY: return "double array";
    case pt::PARAMETER_STRING_ARRAY: return "string array";
  }
  return "unknown type";
}

std::string to_string(const ParameterValue& v) {
  std::ostringstream s;
  std::visit([&](const auto& x) {
    if constexpr (std::is_same_v<std::decay_t<decltype(x)>, bool>) s << (x ? "true" : "false");
    else s << x;
  }, v);
  return s.str();
}

namespace {
// A step is met when the value is within this fraction of a step of from + k * step (doubles carry
// rounding: 0.1 * 3 is not 0.3).
constexpr double kStepTolerance = 1e-9;

std::string range_text(const ParameterSpec& s) {
  std::ostringstream o;
  if (s.float_range) {
    o << "[" << s.float_range->from << ", " << s.float_range->to << "]";
    if (s.float_range->step > 0.0) o << " in steps of " << s.float_range->step;
  } else if (s.int_range) {
    o << "[" << s.int_range->from << ", " << s.int_range->to << "]";
    if (s.int_range->step > 0) o << " in steps of " << s.int_range->step;
  }
  return o.str();
}
}  // namespace

std::string check_parameter(const ParameterSpec& spec, const ParameterValue& v) {
  if (spec.read_only) return "parameter '" + spec.name + "' is read only";
  if (v.index() != spec.value.index()) {
    std::string why = "wrong type: parameter '" + spec.name + "' is a " + parameter_type_name(parameter_type(spec.value)) +
                      ", not a " + parameter_type_name(parameter_type(v));
    if (std::holds_alternative<double>(spec.value) && std::holds_alternative<int64_t>(v))
      why += " (write " + to_string(v) + ".0 for a double)";
    return why;
  }
  if (const double* d = std::get_if<double>(&v); d && spec.float_range) {
    const FloatRange& r = *spec.float_range;
    const bool in = std::isfinite(*d) && *d >= r.from && *d <= r.to;
    bool on_step = true;
    if (in && r.step > 0.0 && *d != r.to) {
      const double k = (*d - r.from) / r.step;
      on_step = std::abs(k - std::round(k)) <= kStepTolerance * std::max(1.0, std::abs(k));
    }
    if (!in || !on_step)
      return "parameter '" + spec.name + "': " + to_string(v) + " is outside " + range_text(spec);
  }
  if (const int64_t* i = std::get_if<int64_t>(&v); i && spec.int_range) {
    const IntRange& r = *spec.int_range;
    const bool in = *i >= r.from && *i <= r.to;
    const bool on_step = !in || r.step == 0 || *i == r.to || (uint64_t(*i - r.from) % r.step) == 0;
    if (!in || !on_step) return "parameter '" + spec.name + "': " + to_string(v) + " is outside " + range_text(spec);
  }
  return "";
}

msg::ParameterValue to_msg(const ParameterValue& v) {
  msg::ParameterValue m;
  m.type(parameter_type(v));
  switch (v.index()) {
    case 0: m.bool_value(std::get<bool>(v)); break;
    case 1: m.integer_value(std::get<int64_t>(v)); break;
    case 2: m.double_value(std::get<double>(v)); break;
    default: m.string_value(std::get<std::string>(v)); break;
  }
  return m;
}

std::optional<ParameterValue> from_msg(const msg::ParameterValue& m) {
  switch (m.type()) {
    case pt::PARAMETER_BOOL: return ParameterValue(m.bool_value());
    case pt::PARAMETER_INTEGER: return ParameterValue(static_cast<int64_t>(m.integer_value()));
    case pt::PARAMETER_DOUBLE: return ParameterValue(m.double_value());
    case pt::PARAMETER_STRING: return ParameterValue(m.string_value());
    default: return std::nullopt;
  }
}

ParameterServer::ParameterServer(Context& ctx) : ctx_(ctx) {
  // Every ROS 2 node has it; here the clock is chosen at start.
  declare_read_only("use_sim_time", ctx.use_sim_time(), "stamps follow /clock (set at start, docs/runtime.md)");
  serve();
}

void ParameterServer::declare(ParameterSpec spec) {
  if (spec.name.empty()) throw std::invalid_argument("a parameter needs a name");
  if (params_.count(spec.name)) throw std::invalid_argument("parameter '" + spec.name + "' declared twice");
  if (spec.float_range && !std::holds_alternative<double>(spec.value))
    throw std::invalid_argument("parameter '" + spec.name + "': a floating point range on a non-double");
  if (spec.int_range && !std::holds_alternative<int64_t>(spec.value))
    throw std::invalid_argument("parameter '" + spec.name + "': an integer range on a non-integer");
  if (!spec.read_only && !spec.apply) throw std::invalid_argument("parameter '" + spec.name + "': nothing applies it");
  ParameterSpec probe = spec;
  probe.read_only = false;
  const std::string why = check_parameter(probe, spec.value);
  if (!why.empty()) throw std::invalid_argument("initial value: " + why);
  params_.emplace(spec.name, std::move(spec));
}

namespace {
/// A parameter of type T whose `apply` takes the plain value.
template <class T>
ParameterSpec typed_spec(const std::string& name, T value, const std::string& description,
                         std::function<std::string(T)> apply) {
  ParameterSpec s;
  s.name = name;
  s.value = value;
  s.description = description;
  s.apply = [apply = std::move(apply)](const ParameterValue& v) { return apply(std::get<T>(v)); };
  return s;
}
}  // namespace

void ParameterServer::declare_double(const std::string& name, double value, const std::string& description,
                                     FloatRange range, std::function<std::string(double)> apply) {
  ParameterSpec s = typed_spec<double>(name, value, description, std::move(apply));
  s.float_range = range;
  declare(std::move(s));
}

void ParameterServer::declare_int(const std::string& name, int64_t value, const std::string& description,
                                  IntRange range, std::function<std::string(int64_t)> apply) {
  ParameterSpec s = typed_spec<int64_t>(name, value, description, std::move(apply));
  s.int_range = range;
  declare(std::move(s));
}

void ParameterServer::declare_bool(const std::string& name, bool value, const std::string& description,
                                   std::function<std::string(bool)> apply) {
  declare(typed_spec<bool>(name, value, description, std::move(apply)));
}

void ParameterServer::declare_read_only(const std::string& name, ParameterValue value, const std::string& description) {
  ParameterSpec s;
  s.name = name;
  s.value = std::move(value);
  s.description = description;
  s.read_only = true;
  declare(std::move(s));
}

std::optional<ParameterValue> ParameterServer::get(const std::string& name) const {
  const auto it = params_.find(name);
  if (it == params_.end()) return std::nullopt;
  return it->second.value;
}

std::vector<std::string> ParameterServer::names() const {
  std::vector<std::string> out;
  for (const auto& kv : params_) out.push_back(kv.first);
  return out;
}

msg::SetParametersResult ParameterServer::refused(const std::string& why) const {
  msg::SetParametersResult r;
  r.successful(false);
  r.reason(why);
  ctx_.log().warn("parameter change refused: {}", why);
  return r;
}

msg::SetParametersResult ParameterServer::set(const std::string& name, const msg::ParameterValue& value) {
  const auto it = params_.find(name);
  if (it == params_.end()) return refused("parameter '" + name + "' is not declared");
  const std::optional<ParameterValue> v = from_msg(value);
  if (!v) {
    return refused("wrong type: parameter '" + name + "' is a " + parameter_type_name(parameter_type(it->second.value)) +
                   ", not a " + parameter_type_name(value.type()));
  }
  std::string why = check_parameter(it->second, *v);
  if (!why.empty()) return refused(why);
  try {
    why = it->second.apply(*v);
  } catch (const std::exception& e) {
    why = e.what();
  }
  if (!why.empty()) return refused("parameter '" + name + "': " + why);
  ctx_.log().info("parameter {} = {} (was {})", name, to_string(*v), to_string(it->second.value));
  it->second.value = *v;
  ++changes_;
  msg::SetParametersResult r;
  r.successful(true);
  return r;
}

msg::ParameterDescriptor ParameterServer::describe(const std::string& name) const {
  msg::ParameterDescriptor d;
  d.name(name);
  const auto it = params_.find(name);
  if (it == params_.end()) return d;  // type PARAMETER_NOT_SET: unknown
  const ParameterSpec& s = it->second;
  d.type(parameter_type(s.value));
  d.description(s.description);
  d.additional_constraints(s.additional_constraints);
  d.read_only(s.read_only);
  if (s.float_range) {
    msg::FloatingPointRange r;
    r.from_value(s.float_range->from);
    r.to_value(s.float_range->to);
    r.step(s.float_range->step);
    d.floating_point_range().push_back(r);
  }
  if (s.int_range) {
    msg::IntegerRange r;
    r.from_value(s.int_range->from);
    r.to_value(s.int_range->to);
    r.step(s.int_range->step);
    d.integer_range().push_back(r);
  }
  return d;
}

void ParameterServer::serve() {
  using namespace rcl_interfaces::srv::dds_;
  get_srv_ = ctx_.create_service<srv::GetParameters>(
      "~/get_parameters", [this](const GetParameters_Request_& req, GetParameters_Response_& res) {
        for (const std::string& n : req.names()) {
          const auto v = get(n);
          res.values().push_back(v ? to_msg(*v) : msg::ParameterValue());  // unknown: PARAMETER_NOT_SET
        }
      });
  set_srv_ = ctx_.create_service<srv::SetParameters>(
      "~/set_parameters", [this](const SetParameters_Request_& req, SetParameters_Response_& res) {
        for (const msg::Parameter& p : req.parameters()) res.results().push_back(set(p.name(), p.value()));
      });
  set_atomic_srv_ = ctx_.create_service<srv::SetParametersAtomically>(
      "~/set_parameters_atomically",
      [this](const SetParametersAtomically_Request_& req, SetParametersAtomically_Response_& res) {
        // All checked first; then applied in order, and rolled back if one is refused by its apply.
        std::set<std::string> seen;
        for (const msg::Parameter& p : req.parameters()) {
          const auto it = params_.find(p.name());
          std::string why;
          if (it == params_.end()) why = "parameter '" + p.name() + "' is not declared";
          else if (!seen.insert(p.name()).second) why = "parameter '" + p.name() + "' given twice";
          else if (const auto v = from_msg(p.value()); !v) why = "parameter '" + p.name() + "': unsupported type";
          else why = check_parameter(it->second, *v);
          if (!why.empty()) {
            res.result(refused(why));
            return;
          }
        }
        std::vector<std::pair<std::string, ParameterValue>> done;
        for (const msg::Parameter& p : req.parameters()) {
          const ParameterValue old = params_.at(p.name()).value;
          msg::SetParametersResult r = set(p.name(), p.value());
          if (!r.successful()) {
            for (auto it = done.rbegin(); it != done.rend(); ++it) set(it->first, to_msg(it->second));
            res.result(r);
            return;
          }
          done.emplace_back(p.name(), old);
        }
        res.result().successful(true);
      });
  list_srv_ = ctx_.create_service<srv::ListParameters>(
      "~/list_parameters", [this](const ListParameters_Request_& req, ListParameters_Response_& res) {
        // rclcpp's rule: a name is listed when no prefix is given or it is a prefix or lies under one,
        // with at most `depth` further '.' levels (0: any); `prefixes` names the groups of those listed.
        const uint64_t depth = req.depth();
        auto levels_ok = [depth](const std::string& rest) {
          return depth == ListParameters_Request_Constants::DEPTH_RECURSIVE ||
                 static_cast<uint64_t>(std::count(rest.begin(), rest.end(), '.')) < depth;
        };
        std::set<std::string> prefixes;
        for (const auto& [name, spec] : params_) {
          bool listed = req.prefixes().empty() && levels_ok(name);
          for (const std::string& p : req.prefixes()) {
            if (name == p || (name.rfind(p + ".", 0) == 0 && levels_ok(name.substr(p.size() + 1)))) listed = true;
          }
          if (!listed) continue;
          res.result().names().push_back(name);
          const auto dot = name.rfind('.');
          if (dot != std::string::npos) prefixes.insert(name.substr(0, dot));
        }
        res.result().prefixes().assign(prefixes.begin(), prefixes.end());
      });
  describe_srv_ = ctx_.create_service<srv::DescribeParameters>(
      "~/describe_parameters", [this](const DescribeParameters_Request_& req, DescribeParameters_Response_& res) {
        for (const std::string& n : req.names()) res.descriptors().push_back(describe(n));
      });
  types_srv_ = ctx_.create_service<srv::GetParameterTypes>(
      "~/get_parameter_types", [this](const GetParameterTypes_Request_& req, GetParameterTypes_Response_& res) {
        for (const std::string& n : req.names()) {
          const auto v = get(n);
          res.types().push_back(v ? parameter_type(*v) : static_cast<uint8_t>(pt::PARAMETER_NOT_SET));
        }
      });
}

}  // namespace flexstereo::core
