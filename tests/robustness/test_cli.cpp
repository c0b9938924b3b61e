// Every CLI tool given a bad input exits non-zero with a message that names that input.
#include <sys/wait.h>

#include "robust_util.hpp"

using namespace flexstereo::robust;

namespace {

/// Exit code and combined output of `flexstereo ARGS`.
std::pair<int, std::string> run_cli(const std::string& args, const std::string& dir) {
  const std::string log = dir + "/cli.log";
  const int rc = std::system((kBin + " " + args + " >" + log + " 2>&1").c_str());
  std::ifstream f(log);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : 128, std::string(std::istreambuf_iterator<char>(f), {})};
}

void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

}  // namespace

TEST(CliBadInput, ExitsNonZeroNamingTheInput) {
  const std::string dir = scratch("cli");
  const std::string bad_yaml = dir + "/broken.yaml", garbage = dir + "/garbage.bin";
  write(bad_yaml, "imu: {rate_hz: [1, 2\n  oops: \"\n");
  write(garbage, "neither an image nor an MCAP recording\n");
  const std::string dataset = dir + "/dataset";  // a dataset whose IMU CSV is garbage
  std::filesystem::create_directories(dataset + "/mav0/imu0");
  std::filesystem::copy_file(dir + "/sensor.yaml", dataset + "/sensor.yaml");
  write(dataset + "/mav0/imu0/data.csv", "#timestamp\n12,a,b,c\n\x01\x02\x03\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"sim --out " + dir + "/sim_out --config " + bad_yaml + " --duration 1", bad_yaml},
      {"calib --dataset " + dir + "/missing --out " + dir + "/p.yaml", dir + "/missing"},
      {"calib --dataset " + dataset + " --out " + dir + "/p.yaml", dataset},
      {"vision --prior " + bad_yaml + " --dataset " + dataset, bad_yaml},
      {"vision --prior " + dir + "/prior.yaml --left " + garbage + " --right " + garbage + " --sensor " + dir +
           "/sensor.yaml",
       garbage},
      {"eval --dataset " + dataset + " --out " + dir + "/eval", dataset},
      {"depth-middlebury --data " + dir + "/no_middlebury", dir + "/no_middlebury"},
      {"mcap info " + garbage, garbage},
      {"mcap info " + dir + "/absent.mcap", dir + "/absent.mcap"},
      {"launch " + bad_yaml, bad_yaml},
  };
  for (const auto& [args, input] : cases) {
    const auto [rc, out] = run_cli(args, dir);
    EXPECT_NE(rc, 0) << "flexstereo " << args << "\n" << out;
    EXPECT_NE(rc, 128) << "crashed: flexstereo " << args << "\n" << out;
    EXPECT_NE(out.find(input), std::string::npos) << "flexstereo " << args << " does not name " << input << ":\n" << out;
  }
  std::filesystem::remove_all(dir);
}
