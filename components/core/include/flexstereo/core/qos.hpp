#pragma once
// QoS comes from Fast DDS XML profile files under bringup/qos/. A topic's *role* (sensor, state, latched,
// image_pair, image, telemetry, ...) names a <data_writer>/<data_reader> profile pair in that file; the
// launch file may map individual topics to other roles. Problems are reported with file, line and name.
#include <map>
#include <set>
#include <stdexcept>
#include <string>

namespace flexstereo::core {

class QosError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The shipped profile file, bringup/qos/flexstereo_qos.xml, where find_data() finds it (installed,
/// /etc/flexstereo in the images, or the source tree): the default of every tool's --qos. Throws naming
/// the places searched.
std::string default_qos_file();

class QosLibrary {
 public:
  QosLibrary() = default;
  /// Parses and loads one XML profiles file into Fast DDS. Throws QosError naming the file and line
  /// on malformed XML or when Fast DDS rejects it.
  void load(const std::string& xml_path);
  /// Maps ROS topic names to roles (overrides the role a component asks for).
  void set_topic_roles(std::map<std::string, std::string> roles) { topic_roles_ = std::move(roles); }

  /// The role that applies to `ros_topic` when the component asks for `default_role`.
  std::string role_for(const std::string& ros_topic, const std::string& default_role) const;
  /// Throws QosError unless the file defines a data_writer (writer=true) or data_reader profile `role`.
  void check_role(const std::string& role, bool writer) const;
  bool has_participant_profile(const std::string& name) const { return participant_profiles_.count(name) > 0; }
  const std::string& participant_profile() const { return default_participant_; }
  const std::set<std::string>& writer_roles() const { return writer_profiles_; }
  const std::set<std::string>& reader_roles() const { return reader_profiles_; }
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  std::set<std::string> writer_profiles_, reader_profiles_, participant_profiles_;
  std::string default_participant_;
  std::map<std::string, std::string> topic_roles_;
};

}  // namespace flexstereo::core
