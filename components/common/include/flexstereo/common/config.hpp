#pragma once
// YAML configuration access that fails loudly and precisely: every error names the file, the key path
// and the problem, and keys nobody read are reported as unknown (typos never pass silently).
#include <yaml-cpp/yaml.h>

#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace flexstereo {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ConfigNode {
 public:
  /// Loads a YAML file; throws ConfigError naming the file on I/O or syntax errors.
  static ConfigNode load_file(const std::string& path);
  /// Parses YAML text; `source` names it in errors and is the base for relative paths.
  static ConfigNode load_string(const std::string& text, const std::string& source);
  /// Wraps an in-memory node; `source` names it in error messages.
  static ConfigNode from_node(const YAML::Node& node, const std::string& source);
  ConfigNode() = default;

  bool has(const std::string& key) const;
  /// A child map (empty node if absent, so optional sections read their defaults).
  ConfigNode child(const std::string& key) const;
  /// Elements of a sequence child.
  std::vector<ConfigNode> children(const std::string& key) const;

  template <typename T>
  T get(const std::string& key, const T& fallback) const {
    if (!has(key)) return fallback;
    return convert<T>(key);
  }
  template <typename T>
  T require(const std::string& key) const {
    if (!has(key)) throw error(key, "missing required key");
    return convert<T>(key);
  }
  /// get() with an inclusive range check: wrong units/ranges fail at start, not in flight.
  double get_in_range(const std::string& key, double fallback, double lo, double hi) const;
  int get_int_in_range(const std::string& key, int fallback, int lo, int hi) const;
  /// Fixed-length numeric list, e.g. a 3-vector.
  std::vector<double> get_vector(const std::string& key, const std::vector<double>& fallback,
                                 size_t expected_size) const;

  /// Marks `key` as checked by someone else (e.g. a component's parameters inside a launch file):
  /// check_all_used() on this node then does not look inside it.
  void delegate(const std::string& key) const { mark_used(key); state_->delegated.insert(path_of(key)); }
  /// Throws if this node (recursively) holds keys that no get/require/child call touched.
  void check_all_used() const;

  ConfigError error(const std::string& key, const std::string& problem) const;
  const std::string& source() const { return state_->source; }
  std::string path_of(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  const YAML::Node& yaml() const { return node_; }
  /// The keys of this mapping (empty when absent); throws naming the source for a non-mapping or a
  /// complex (non-scalar) key.
  std::vector<std::string> keys() const;
  /// Directory of the source file, for resolving relative paths inside it.
  std::string base_dir() const;
  std::string resolve_path(const std::string& p) const;

 private:
  struct State {
    std::string source;
    std::set<std::string> used;
    std::set<std::string> delegated;
  };
  template <typename T>
  T convert(const std::string& key) const {
    mark_used(key);
    try {
      return node_[key].as<T>();
    } catch (const YAML::Exception&) {
      throw error(key, "has the wrong type (value: '" + scalar_text(key) + "')");
    }
  }
  void mark_used(const std::string& key) const;
  std::string scalar_text(const std::string& key) const;
  void collect_unused(const YAML::Node& n, const std::string& path, std::vector<std::string>& out) const;

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<State> state_ = std::make_shared<State>();
};

}  // namespace flexstereo
