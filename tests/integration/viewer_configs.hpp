#pragma once
// What the shipped viewer configurations (bringup/viewers: Foxglove layout, rviz2 config) refer to,
// checked against what a running pipeline publishes: every topic exists with a type the panel or display
// draws, every plotted message path ends in a number of that type's ROS 2 definition, every frame is in
// the TF tree. The structure is checked as Foxglove and rviz2 read it (mosaic tree of configured panels
// of known types; a Visualization Manager with Displays and a fixed frame).
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "flexstereo_msgs/ros2msg_schemas.hpp"

namespace flexstereo::test {

struct ViewerRefs {
  std::map<std::string, std::set<std::string>> topics;  // topic -> types the panel/display accepts
  std::vector<std::string> plot_paths;                  // Foxglove message paths that must be numeric
  std::set<std::string> frames;                         // TF frames the view follows
  std::vector<std::string> errors;                      // structure problems
};

inline std::set<std::string> types(std::initializer_list<const char*> l) { return {l.begin(), l.end()}; }

/// Definitions of `ros_type` and its dependencies from the compiled-in ros2msg schema, by full name.
inline std::map<std::string, std::vector<std::pair<std::string, std::string>>> msg_fields(const std::string& ros_type) {
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> out;
  const char* schema = flexstereo_msgs::ros2msg_schema(ros_type);
  if (!schema) return out;
  std::istringstream in(schema);
  std::string line, current = ros_type;
  while (std::getline(in, line)) {
    if (line.rfind("MSG: ", 0) == 0) {
      const std::string n = line.substr(5);  // pkg/Name
      current = n.substr(0, n.find('/')) + "/msg/" + n.substr(n.find('/') + 1);
      continue;
    }
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream f(line);
    std::string type, name;
    if (!(f >> type >> name) || type.find('=') != std::string::npos || name.find('=') != std::string::npos) continue;
    out[current].emplace_back(type, name);
  }
  return out;
}

/// True when `path` (after the topic: `.a.b[0].c`) ends in a numeric field of `ros_type`.
inline bool numeric_path(const std::string& ros_type, const std::string& path, std::string& why) {
  static const std::set<std::string> kNumeric = {"bool",  "byte",   "char",   "float32", "float64", "int8",
                                                 "uint8", "int16",  "uint16", "int32",   "uint32",  "int64",
                                                 "uint64"};
  const auto defs = msg_fields(ros_type);
  std::string type = ros_type;
  std::istringstream parts(path.substr(1));
  std::string part;
  while (std::getline(parts, part, '.')) {
    const bool indexed = part.find('[') != std::string::npos;
    const std::string name = part.substr(0, part.find('['));
    const auto it = defs.find(type);
    if (it == defs.end()) return why = "no definition of " + type, false;
    std::string field_type;
    for (const auto& [t, n] : it->second)
      if (n == name) field_type = t;
    if (field_type.empty()) return why = type + " has no field '" + name + "'", false;
    const auto bracket = field_type.find('[');
    if (indexed != (bracket != std::string::npos)) return why = "'" + part + "' indexes a scalar or misses an index", false;
    field_type = field_type.substr(0, bracket);
    if (kNumeric.count(field_type)) {
      if (parts.peek() != EOF) return why = "'" + name + "' is a number, the path goes on", false;
      return true;
    }
    if (field_type.find('/') == std::string::npos) field_type = type.substr(0, type.find('/')) + "/" + field_type;
    type = field_type.substr(0, field_type.find('/')) + "/msg/" + field_type.substr(field_type.find('/') + 1);
  }
  return why = path + " ends in " + type + ", not a number", false;
}

inline void walk_mosaic(const nlohmann::json& node, const nlohmann::json& config, ViewerRefs& r, std::set<std::string>& seen) {
  if (node.is_string()) {
    const std::string id = node.get<std::string>();
    if (!config.contains(id)) r.errors.push_back("layout names panel '" + id + "' that configById lacks");
    seen.insert(id);
    return;
  }
  if (!node.is_object() || !node.contains("first") || !node.contains("second") || !node.contains("direction")) {
    r.errors.push_back("mosaic node is neither a panel id nor {direction, first, second}: " + node.dump());
    return;
  }
  const std::string d = node["direction"].get<std::string>();
  if (d != "row" && d != "column") r.errors.push_back("mosaic direction '" + d + "'");
  walk_mosaic(node["first"], config, r, seen);
  walk_mosaic(node["second"], config, r, seen);
}

inline ViewerRefs foxglove_layout_refs(const std::string& file) {
  ViewerRefs r;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(file));
  for (const char* k : {"configById", "layout", "globalVariables", "userNodes", "playbackConfig"})
    if (!j.contains(k)) r.errors.push_back(std::string("no top-level '") + k + "'");
  const nlohmann::json config = j.value("configById", nlohmann::json::object());
  std::set<std::string> seen;
  walk_mosaic(j.value("layout", nlohmann::json()), config, r, seen);
  static const std::set<std::string> kPanels = {"3D", "Image", "Plot", "DiagnosticSummary", "DiagnosticStatusPanel",
                                                "RawMessages", "StateTransitions", "Table", "Indicator", "Gauge",
                                                "Log", "Parameters", "TopicGraph", "Publish", "CallService"};
  const auto image_types = types({"sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage"});
  for (const auto& [id, c] : config.items()) {
    const std::string kind = id.substr(0, id.find('!'));
    if (id.find('!') == std::string::npos || !kPanels.count(kind)) r.errors.push_back("panel id '" + id + "' is not Type!id of a known panel");
    if (!seen.count(id)) r.errors.push_back("panel '" + id + "' is configured but not in the layout");
    if (kind == "3D") {
      r.frames.insert(c.at("followTf").get<std::string>());
      const nlohmann::json shown = c.value("topics", nlohmann::json::object());  // items() of a temporary dangles
      for (const auto& [topic, t] : shown.items())
        r.topics[topic] = types({"sensor_msgs/msg/PointCloud2", "sensor_msgs/msg/CameraInfo", "sensor_msgs/msg/Image",
                                 "sensor_msgs/msg/CompressedImage"});
    } else if (kind == "Image") {
      const auto& m = c.at("imageMode");
      r.topics[m.at("imageTopic").get<std::string>()] = image_types;
      if (m.contains("calibrationTopic")) r.topics[m["calibrationTopic"].get<std::string>()] = types({"sensor_msgs/msg/CameraInfo"});
    } else if (kind == "Plot") {
      for (const auto& p : c.at("paths")) r.plot_paths.push_back(p.at("value").get<std::string>());
    } else if (kind == "DiagnosticSummary") {
      r.topics[c.at("topicToRender").get<std::string>()] = types({"diagnostic_msgs/msg/DiagnosticArray"});
    } else if (kind == "RawMessages") {
      r.topics[c.at("topicPath").get<std::string>()] = {};  // any type
    }
  }
  return r;
}

inline ViewerRefs rviz_refs(const std::string& file) {
  ViewerRefs r;
  const YAML::Node root = YAML::LoadFile(file);
  const YAML::Node vm = root["Visualization Manager"];
  if (!vm || !vm["Displays"] || !vm["Global Options"] || !vm["Global Options"]["Fixed Frame"]) {
    r.errors.push_back("no Visualization Manager with Displays and Global Options/Fixed Frame");
    return r;
  }
  r.frames.insert(vm["Global Options"]["Fixed Frame"].as<std::string>());
  const std::map<std::string, std::set<std::string>> kDisplays = {
      {"rviz_default_plugins/PointCloud2", types({"sensor_msgs/msg/PointCloud2"})},
      {"rviz_default_plugins/Image", types({"sensor_msgs/msg/Image"})},
      {"rviz_default_plugins/Camera", types({"sensor_msgs/msg/Image"})},
      {"rviz_default_plugins/TF", {}},
      {"rviz_default_plugins/Grid", {}}};
  for (const auto& d : vm["Displays"]) {
    const std::string cls = d["Class"].as<std::string>("");
    const auto it = kDisplays.find(cls);
    if (it == kDisplays.end()) {
      r.errors.push_back("display class '" + cls + "' is not one this check knows");
      continue;
    }
    if (!d["Topic"]) continue;
    const std::string topic = d["Topic"]["Value"].as<std::string>();
    r.topics[topic] = it->second;
    if (cls == "rviz_default_plugins/Camera")  // its calibration: the sibling camera_info, as image_transport pairs them
      r.topics[topic.substr(0, topic.rfind('/')) + "/camera_info"] = types({"sensor_msgs/msg/CameraInfo"});
    if (cls == "rviz_default_plugins/TF") r.topics["/tf"] = types({"tf2_msgs/msg/TFMessage"});
  }
  r.topics["/tf"] = types({"tf2_msgs/msg/TFMessage"});  // every display is placed through TF
  return r;
}

}  // namespace flexstereo::test
