// Launch files fail at start with file, key and problem.
#include <gtest/gtest.h>

#include <fstream>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/launch.hpp"

using namespace flexstereo;

namespace {

class Dummy : public core::Component {
 public:
  explicit Dummy(core::Context& ctx) : Component(ctx) { ctx.params().get<double>("rate_hz", 1.0); }
};

std::string write_launch(const std::string& name, const std::string& body) {
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + name;
  std::ofstream(path) << "qos: " << FLEXSTEREO_SOURCE_DIR << "/bringup/qos/flexstereo_qos.xml\n" << body;
  return path;
}

std::string load_error(const std::string& path) {
  try {
    core::LaunchSpec::load(path);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

struct RegisterDummy {
  RegisterDummy() {
    core::ComponentRegistry::instance().add("dummy", "test component",
                                            [](core::Context& c) { return std::make_unique<Dummy>(c); });
  }
} register_dummy;

}  // namespace

TEST(Launch, ParsesProcessesAndComponents) {
  const auto path = write_launch("ok.yaml", R"(
processes:
  - name: onboard
    components:
      - {type: dummy, name: a, nice: 10, parameters: {rate_hz: 5}}
      - {type: dummy}
  - name: ground
    respawn: true
    retain_memory: false
    components: [{type: dummy, name: c}]
)");
  const auto spec = core::LaunchSpec::load(path);
  ASSERT_EQ(spec.processes.size(), 2u);
  EXPECT_EQ(spec.start_interval_s, 0.0);  // processes start together unless the file staggers them
  EXPECT_TRUE(spec.processes[0].retain_memory);  // the default: freed pages stay for the next frame
  EXPECT_FALSE(spec.processes[1].retain_memory);
  EXPECT_EQ(spec.processes[0].components[0].nice, 10);
  EXPECT_EQ(spec.processes[0].components[1].nice, 0);
  EXPECT_EQ(spec.processes[0].components[1].name, "dummy");
  EXPECT_TRUE(spec.processes[1].respawn);
  EXPECT_EQ(spec.processes[0].components[0].params.get<double>("rate_hz", 0), 5.0);
}

TEST(Launch, UnknownKeyIsNamed) {
  const auto err =
      load_error(write_launch("typo.yaml", "procesess: []\nprocesses: [{name: p, components: [{type: dummy}]}]\n"));
  EXPECT_NE(err.find("procesess"), std::string::npos) << err;
  EXPECT_NE(err.find("typo.yaml"), std::string::npos) << err;
}

TEST(Launch, UnknownComponentTypeIsNamed) {
  const auto err = load_error(write_launch("type.yaml", "processes: [{name: p, components: [{type: nosuch}]}]\n"));
  EXPECT_NE(err.find("nosuch"), std::string::npos) << err;
  EXPECT_NE(err.find("processes[0].components[0].type"), std::string::npos) << err;
}

TEST(Launch, MissingQosFileAndEmptyProcessFail) {
  EXPECT_NE(load_error(write_launch("empty.yaml", "processes: [{name: p, components: []}]\n")).find("components"),
            std::string::npos);
  const std::string path = ::testing::TempDir() + "noqos.yaml";
  std::ofstream(path) << "qos: missing.xml\nprocesses: [{name: p, components: [{type: dummy}]}]\n";
  const auto spec = core::LaunchSpec::load(path);
  core::QosLibrary q;
  EXPECT_THROW(q.load(spec.qos_file), core::QosError);
}

TEST(Launch, MalformedYamlNamesLine) {
  const std::string path = ::testing::TempDir() + "syntax.yaml";
  std::ofstream(path) << "qos: a.xml\nprocesses: [\n  {name: p\n";
  const auto err = load_error(path);
  EXPECT_NE(err.find("syntax.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find("line"), std::string::npos) << err;
}

TEST(Launch, SubstitutesArgsDefaultsAndFailsOnUnset) {
  const auto path = write_launch("args.yaml", "processes: [{name: p, components: [{type: dummy, name: '${who}', "
                                              "parameters: {rate_hz: '${rate:-2.5}'}}]}]\n");
  const auto spec = core::LaunchSpec::load(path, {{"who", "alice"}});
  EXPECT_EQ(spec.processes[0].components[0].name, "alice");
  EXPECT_EQ(spec.processes[0].components[0].params.get<double>("rate_hz", 0), 2.5);
  const auto spec2 = core::LaunchSpec::load(path, {{"who", "bob"}, {"rate", "7"}});
  EXPECT_EQ(spec2.processes[0].components[0].params.get<double>("rate_hz", 0), 7.0);
  try {
    core::LaunchSpec::load(path);
    FAIL() << "expected an error for the unset ${who}";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("${who}"), std::string::npos) << e.what();
  }
}

TEST(Launch, MissingParamsFileNamesLaunchFileAndKey) {
  const std::string err = load_error(write_launch(
      "params.yaml", "processes: [{name: p, components: [{type: t, params_file: nowhere/x.yaml}]}]\n"));
  EXPECT_NE(err.find("params.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find("params_file"), std::string::npos) << err;
  EXPECT_NE(err.find("nowhere/x.yaml"), std::string::npos) << err;
}

TEST(Launch, ComplexKeysAreErrorsNamingTheFile) {
  const std::string err = load_error(write_launch(
      "complex.yaml", "topic_roles: {? {a: b} : state}\nprocesses: [{name: p, components: [{type: dummy}]}]\n"));
  EXPECT_NE(err.find("complex.yaml"), std::string::npos) << err;
  EXPECT_NE(err.find("topic_roles"), std::string::npos) << err;
}

// A respawned process must not get the id (and so the SHM ports) of the one it replaces.
TEST(Launch, EveryIncarnationGetsAParticipantIdNoRunningProcessHolds) {
  using core::kLaunchParticipantIds;
  using core::next_participant_id;
  EXPECT_EQ(next_participant_id(-1, {}), 0);
  EXPECT_EQ(next_participant_id(0, {0}), 1);
  // Three processes 0, 1, 2; process 1 dies and respawns: not 1 again, and none of the live ones.
  EXPECT_EQ(next_participant_id(2, {0, 2}), 3);
  // Cycling past the end skips the ids still held.
  EXPECT_EQ(next_participant_id(kLaunchParticipantIds - 1, {0, 1}), 2);
  std::set<int> all;
  for (int i = 0; i < kLaunchParticipantIds; ++i) all.insert(i);
  EXPECT_THROW(next_participant_id(5, all), std::runtime_error);
}
