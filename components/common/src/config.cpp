#include "flexstereo/common/config.hpp"
#include "flexstereo/common/yaml_number.hpp"

#include <charconv>
#include <filesystem>
#include <sstream>

namespace flexstereo {

ConfigNode ConfigNode::load_file(const std::string& path) {
  if (!std::filesystem::exists(path)) throw ConfigError(path + ": file not found");
  ConfigNode c;
  try {
    c.node_ = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (c.node_.IsNull()) c.node_ = YAML::Node(YAML::NodeType::Map);
  if (!c.node_.IsMap()) throw ConfigError(path + ": top level must be a map");
  c.state_->source = path;
  return c;
}

ConfigNode ConfigNode::load_string(const std::string& text, const std::string& source) {
  ConfigNode c;
  try {
    c.node_ = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (c.node_.IsNull()) c.node_ = YAML::Node(YAML::NodeType::Map);
  if (!c.node_.IsMap()) throw ConfigError(source + ": top level must be a map");
  c.state_->source = source;
  return c;
}

ConfigNode ConfigNode::from_node(const YAML::Node& node, const std::string& source) {
  ConfigNode c;
  c.node_ = node ? node : YAML::Node(YAML::NodeType::Map);
  c.state_->source = source;
  return c;
}

bool ConfigNode::has(const std::string& key) const {
  return node_.IsMap() && node_[key] && !node_[key].IsNull();
}

void ConfigNode::mark_used(const std::string& key) const { state_->used.insert(path_of(key)); }

ConfigNode ConfigNode::child(const std::string& key) const {
  mark_used(key);
  ConfigNode c;
  c.state_ = state_;
  c.path_ = path_of(key);
  if (has(key)) {
    if (!node_[key].IsMap()) throw error(key, "must be a map");
    c.node_ = node_[key];
  } else {
    c.node_ = YAML::Node(YAML::NodeType::Map);
  }
  return c;
}

std::vector<ConfigNode> ConfigNode::children(const std::string& key) const {
  mark_used(key);
  std::vector<ConfigNode> out;
  if (!has(key)) return out;
  if (!node_[key].IsSequence()) throw error(key, "must be a list");
  for (size_t i = 0; i < node_[key].size(); ++i) {
    ConfigNode c;
    c.state_ = state_;
    c.path_ = path_of(key) + "[" + std::to_string(i) + "]";
    c.node_ = node_[key][i];
    mark_used(key + "[" + std::to_string(i) + "]");
    out.push_back(c);
  }
  return out;
}

double ConfigNode::get_in_range(const std::string& key, double fallback, double lo, double hi) const {
  const double v = get<double>(key, fallback);
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << "value " << v << " out of range [" << lo << ", " << hi << "]";
    throw error(key, os.str());
  }
  return v;
}

int ConfigNode::get_int_in_range(const std::string& key, int fallback, int lo, int hi) const {
  const int v = get<int>(key, fallback);
  if (v < lo || v > hi) {
    throw error(key, "value " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "]");
  }
  return v;
}

std::vector<double> ConfigNode::get_vector(const std::string& key, const std::vector<double>& fallback,
                                           size_t expected_size) const {
  const std::vector<double> v = get<std::vector<double>>(key, fallback);
  if (v.size() != expected_size) {
    throw error(key, "expects " + std::to_string(expected_size) + " numbers, got " + std::to_string(v.size()));
  }
  return v;
}

ConfigError ConfigNode::error(const std::string& key, const std::string& problem) const {
  return ConfigError(state_->source + ": key '" + path_of(key) + "': " + problem);
}

std::string ConfigNode::scalar_text(const std::string& key) const {
  std::ostringstream os;
  os << node_[key];
  return os.str();
}

void ConfigNode::collect_unused(const YAML::Node& n, const std::string& path,
                                std::vector<std::string>& out) const {
  if (!n.IsMap()) return;
  for (const auto& kv : n) {
    // A complex key (`? {a: b}`) is never one we read: report it as unused, by its YAML text.
    std::ostringstream key_text;
    if (!kv.first.IsScalar()) key_text << YAML::Dump(kv.first);
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "<complex key " + key_text.str() + ">";
    const std::string p = path.empty() ? k : path + "." + k;
    if (!state_->used.count(p)) {
      out.push_back(p);
    } else if (state_->delegated.count(p)) {
      continue;
    } else if (kv.second.IsMap()) {
      collect_unused(kv.second, p, out);
    } else if (kv.second.IsSequence()) {
      for (size_t i = 0; i < kv.second.size(); ++i) {
        collect_unused(kv.second[i], p + "[" + std::to_string(i) + "]", out);
      }
    }
  }
}

std::vector<std::string> ConfigNode::keys() const {
  std::vector<std::string> out;
  if (!node_ || node_.IsNull()) return out;
  if (!node_.IsMap()) throw ConfigError(state_->source + ": key '" + path_ + "': expected a mapping");
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) throw ConfigError(state_->source + ": key '" + path_ + "': keys must be plain scalars");
    out.push_back(kv.first.Scalar());
  }
  return out;
}

void ConfigNode::check_all_used() const {
  std::vector<std::string> unused;
  collect_unused(node_, path_, unused);
  if (unused.empty()) return;
  std::string list;
  for (const auto& u : unused) list += (list.empty() ? "'" : ", '") + u + "'";
  throw ConfigError(state_->source + ": unknown key(s) " + list + " (misspelt, or not a parameter here)");
}

std::string ConfigNode::base_dir() const {
  const std::filesystem::path p(state_->source);
  return p.has_parent_path() ? p.parent_path().string() : std::string(".");
}

std::string ConfigNode::resolve_path(const std::string& p) const {
  const std::filesystem::path fp(p);
  if (fp.is_absolute()) return p;
  return (std::filesystem::path(base_dir()) / fp).lexically_normal().string();
}

std::string yaml_number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace flexstereo
