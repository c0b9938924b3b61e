#include "flexstereo/core/qos.hpp"

#include <tinyxml2.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include <filesystem>

#include "flexstereo/common/data_dir.hpp"

namespace flexstereo::core {

std::string default_qos_file() { return find_data("bringup/qos/flexstereo_qos.xml"); }


using eprosima::fastdds::dds::DomainParticipantFactory;

void QosLibrary::load(const std::string& xml_path) {
  if (!std::filesystem::exists(xml_path)) throw QosError(xml_path + ": QoS profile file not found");
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(xml_path.c_str()) != tinyxml2::XML_SUCCESS) {
    throw QosError(xml_path + ": malformed XML at line " + std::to_string(doc.ErrorLineNum()) + ": " + doc.ErrorStr());
  }
  const tinyxml2::XMLElement* root = doc.RootElement();
  const tinyxml2::XMLElement* profiles = root ? root->FirstChildElement("profiles") : nullptr;
  if (!root || std::string(root->Name()) != "dds" || !profiles) {
    throw QosError(xml_path + ": expected <dds><profiles>...</profiles></dds>");
  }
  for (auto* e = profiles->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string tag = e->Name();
    const char* name = e->Attribute("profile_name");
    if (tag == "transport_descriptors" || tag == "topic" || tag == "types") continue;
    if (!name)
      throw QosError(xml_path + ":" + std::to_string(e->GetLineNum()) + ": <" + tag + "> without profile_name");
    if (tag == "data_writer") writer_profiles_.insert(name);
    if (tag == "data_reader") reader_profiles_.insert(name);
    if (tag == "participant") {
      participant_profiles_.insert(name);
      if (default_participant_.empty() || e->BoolAttribute("is_default_profile")) default_participant_ = name;
    }
  }
  if (DomainParticipantFactory::get_instance()->load_XML_profiles_file(xml_path) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw QosError(xml_path +
                   ": Fast DDS rejected the profiles (an element or value it does not know; "
                   "its log above names it)");
  }
  file_ = xml_path;
}

std::string QosLibrary::role_for(const std::string& ros_topic, const std::string& default_role) const {
  const auto it = topic_roles_.find(ros_topic);
  return it == topic_roles_.end() ? default_role : it->second;
}

void QosLibrary::check_role(const std::string& role, bool writer) const {
  const auto& roles = writer ? writer_profiles_ : reader_profiles_;
  if (!roles.count(role)) {
    throw QosError((file_.empty() ? std::string("no QoS file loaded") : file_) + ": no <" +
                   (writer ? "data_writer" : "data_reader") + " profile_name=\"" + role + "\">");
  }
}

}  // namespace flexstereo::core
