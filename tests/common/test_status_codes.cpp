// The status enums against their message codes: every defined code maps back, nothing else does.
#include <gtest/gtest.h>

#include "flexstereo/common/measurements.hpp"

namespace flexstereo {

TEST(StatusCodes, EveryDefinedCodeRoundTripsAndUndefinedCodesAreRefused) {
  for (int c = 0; c < 256; ++c) {
    const auto v = vision_status_from_code(uint8_t(c));
    ASSERT_EQ(v.has_value(), c <= 4) << c;
    if (v) {
      EXPECT_EQ(uint8_t(*v), c);
    }
    const auto h = health_status_from_code(uint8_t(c));
    ASSERT_EQ(h.has_value(), c <= 3) << c;
    if (h) {
      EXPECT_EQ(uint8_t(*h), c);
    }
  }
  EXPECT_STREQ(to_string(HealthStatus::kOk), "ok");
  EXPECT_STREQ(to_string(VisionStatus::kRejectedGate), "rejected_gate");
}

}  // namespace flexstereo
