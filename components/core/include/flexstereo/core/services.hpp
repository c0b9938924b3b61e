#pragma once
// The ROS 2 service types flexstereo serves or calls, each a tag `flexstereo::srv::Name` mapping to its
// generated request/response (ServiceTypes) and their type support (TypeSupportOf), and the
// rcl_interfaces messages the parameter services carry. Include this with core/component.hpp to use
// Context::create_service / create_client.
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/service.hpp"
#include "rcl_interfaces/msg/dds_/ParameterType_.h"
#include "rcl_interfaces/srv/dds_/DescribeParameters_PubSubTypes.h"
#include "rcl_interfaces/srv/dds_/GetParameterTypes_PubSubTypes.h"
#include "rcl_interfaces/srv/dds_/GetParameters_PubSubTypes.h"
#include "rcl_interfaces/srv/dds_/ListParameters_PubSubTypes.h"
#include "rcl_interfaces/srv/dds_/SetParametersAtomically_PubSubTypes.h"
#include "rcl_interfaces/srv/dds_/SetParameters_PubSubTypes.h"
#include "std_srvs/srv/dds_/Empty_PubSubTypes.h"
#include "std_srvs/srv/dds_/Trigger_PubSubTypes.h"

#define FLEXSTEREO_SERVICE_SUPPORT(PKG, NAME)                          \
  FLEXSTEREO_TYPE_SUPPORT(PKG::srv::dds_, NAME##_Request_)             \
  FLEXSTEREO_TYPE_SUPPORT(PKG::srv::dds_, NAME##_Response_)            \
  namespace flexstereo::srv {                                          \
  struct NAME {};                                                      \
  }                                                                    \
  template <>                                                          \
  struct flexstereo::core::ServiceTypes<flexstereo::srv::NAME> {       \
    using Request = PKG::srv::dds_::NAME##_Request_;                   \
    using Response = PKG::srv::dds_::NAME##_Response_;                 \
    static constexpr const char* kRosType = #PKG "/srv/" #NAME;        \
  };

FLEXSTEREO_SERVICE_SUPPORT(std_srvs, Trigger)
FLEXSTEREO_SERVICE_SUPPORT(std_srvs, Empty)
FLEXSTEREO_SERVICE_SUPPORT(rcl_interfaces, GetParameters)
FLEXSTEREO_SERVICE_SUPPORT(rcl_interfaces, SetParameters)
FLEXSTEREO_SERVICE_SUPPORT(rcl_interfaces, SetParametersAtomically)
FLEXSTEREO_SERVICE_SUPPORT(rcl_interfaces, ListParameters)
FLEXSTEREO_SERVICE_SUPPORT(rcl_interfaces, DescribeParameters)
FLEXSTEREO_SERVICE_SUPPORT(rcl_interfaces, GetParameterTypes)

namespace flexstereo::msg {
using Parameter = rcl_interfaces::msg::dds_::Parameter_;
using ParameterValue = rcl_interfaces::msg::dds_::ParameterValue_;
using ParameterDescriptor = rcl_interfaces::msg::dds_::ParameterDescriptor_;
using SetParametersResult = rcl_interfaces::msg::dds_::SetParametersResult_;
using FloatingPointRange = rcl_interfaces::msg::dds_::FloatingPointRange_;
using IntegerRange = rcl_interfaces::msg::dds_::IntegerRange_;
namespace ParameterType = rcl_interfaces::msg::dds_::ParameterType_Constants;
}  // namespace flexstereo::msg
