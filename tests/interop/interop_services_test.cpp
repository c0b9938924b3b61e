// ROS 2 services across vendors, against the real baseline_filter component (in this process, over
// DDS on loopback): its ~/reset called by a Cyclone DDS client speaking rmw_cyclonedds's convention
// (cyclone_service_client.c: the request header in the payload) and by a Fast DDS client in another
// participant speaking rmw_fastrtps's (the sample identity, core::ServiceClient). The filter has no
// prior here, so it answers "no prior yet" (success false): what matters is that each client gets the
// filter's own answer, decoded, for each of its calls.
#include <gtest/gtest.h>
#include <unistd.h>

#include <random>

#include "dds_participant.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/services.hpp"
#include "flexstereo/filter/components.hpp"
#include "peer_process.hpp"

using namespace flexstereo;
using std::chrono::milliseconds;

TEST(ServicesAcrossVendors, FilterResetFromCycloneAndFastDds) {
  filter::register_filter_components();
  std::random_device rd;
  const int domain = static_cast<int>(1 + rd() % 200);
  const std::string ns = "/flexstereo_srv_" + std::to_string(getpid());
  const std::string service = ns + "/filter/reset";

  auto server_participant = test::test_participant(domain, "estimation", INTEROP_QOS_FILE);
  core::Context filter_ctx("filter", ns, server_participant, ConfigNode());
  auto filter = core::ComponentRegistry::instance().create("baseline_filter", filter_ctx);

  // rmw_cyclonedds convention: header {client id, sequence number} echoed in the reply.
  msgs_test::PeerProcess cyclone({CYCLONE_SERVICE_CLIENT_PATH, "--domain", std::to_string(domain), "--service",
                                  service, "--calls", "3", "--timeout", "30"});
  for (int seq = 1; seq <= 3; ++seq) {
    const std::string line = "reply seq=" + std::to_string(seq) + " success=0 message=no prior yet: nothing to reset";
    EXPECT_TRUE(cyclone.wait_for_line(line, milliseconds(30000))) << "expected '" << line << "'; Cyclone said:\n"
                                                                 << cyclone.output();
  }
  EXPECT_EQ(cyclone.wait_exit(milliseconds(10000)), 0) << cyclone.output();

  // rmw_fastrtps convention, from a participant of its own (discovered, vendor eProsima).
  auto client_participant = test::test_participant(domain, "ground", INTEROP_QOS_FILE);
  core::Context caller("caller", ns, client_participant, ConfigNode());
  auto client = caller.create_client<srv::Trigger>(service);
  ASSERT_TRUE(client->wait_for_service(milliseconds(20000)));
  for (int i = 0; i < 3; ++i) {
    const auto res = client->call({}, milliseconds(10000));
    ASSERT_TRUE(res.has_value()) << "call " << i;
    EXPECT_FALSE(res->success());
    EXPECT_EQ(res->message(), "no prior yet: nothing to reset");
  }
  caller.stop();
  filter_ctx.stop();
}
