#include <gtest/gtest.h>

#include "flexstereo/core/topic_names.hpp"

using namespace flexstereo::core;

TEST(TopicNames, RosToDdsAddsRtPrefix) {
  EXPECT_EQ(to_dds_topic("/flexstereo/imu1"), "rt/flexstereo/imu1");
  EXPECT_EQ(to_ros_topic("rt/flexstereo/imu1"), "/flexstereo/imu1");
  EXPECT_EQ(to_ros_topic("ros_discovery_info"), "");
}

TEST(TopicNames, RejectsInvalidNames) {
  for (const char* bad : {"flexstereo/imu", "/a//b", "/a/", "/a/1b", "/a-b", "/"}) {
    EXPECT_THROW(to_dds_topic(bad), std::invalid_argument) << bad;
  }
}

TEST(TopicNames, ResolvesRelativeNamesAgainstNamespace) {
  EXPECT_EQ(resolve_topic("/flexstereo", "imu1"), "/flexstereo/imu1");
  EXPECT_EQ(resolve_topic("/flexstereo/", "imu1"), "/flexstereo/imu1");
  EXPECT_EQ(resolve_topic("/flexstereo", "/tf"), "/tf");
  EXPECT_EQ(resolve_topic("", "imu1"), "/imu1");
}
