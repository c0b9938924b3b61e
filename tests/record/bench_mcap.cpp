// MCAP streaming benchmark (scripts/bench-mcap.sh runs it; docs/record.md records the figures):
//   bench_mcap write FILE [--gb 2] [--compression zstd|lz4|none] [--pair-hz 20] [--imu-hz 200]
//       a recording of realistic messages: 720x480 mono8 StereoImagePairs (textured, with sensor noise) and
//       two IMUs, serialized as on DDS, until the file reaches --gb GiB
//   bench_mcap read FILE
//       replays it through Playback (the path `flexstereo mcap play` uses) as fast as possible (rate 0),
//       then prints messages, bytes, seconds, s/GiB and this process's peak RSS (VmHWM)
//   bench_mcap rss -- COMMAND [ARGS...]
//       runs COMMAND (e.g. `flexstereo mcap play FILE --rate 0`) and prints its wall time and peak RSS
//       (wait4's ru_maxrss), exiting with its exit code
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "flexstereo/core/cdr.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/record/player.hpp"
#include "flexstereo/record/ros2.hpp"

using namespace flexstereo;
using Clock = std::chrono::steady_clock;

namespace {

long vm_hwm_kib() {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

double cpu_s(const struct rusage& ru) {
  return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

msg::Time stamp(int64_t t) { return msg::to_time(t); }

int write(const std::string& file, double gib, const std::string& compression, double pair_hz, double imu_hz) {
  record::WriterOptions o;
  o.compression = record::parse_compression(compression);
  record::Ros2Writer w(file, o);
  const uint16_t pair_ch = w.add_topic("/flexstereo/stereo/pair", "flexstereo_msgs/msg/StereoImagePair", {true, false, 4});
  const uint16_t imu1 = w.add_topic("/flexstereo/imu1", "sensor_msgs/msg/Imu", {false, false, 5});
  const uint16_t imu2 = w.add_topic("/flexstereo/imu2", "sensor_msgs/msg/Imu", {false, false, 5});
  // A textured scene larger than the image, panned frame by frame, plus fresh sensor noise per frame:
  // compresses about as a rendered flight does (not to nothing, not incompressible).
  cv::Mat scene(960, 1440, CV_8UC1);
  cv::randu(scene, 0, 255);
  cv::GaussianBlur(scene, scene, cv::Size(0, 0), 6.0);
  cv::normalize(scene, scene, 0, 255, cv::NORM_MINMAX);
  cv::Mat noise(480, 720, CV_8UC1), left, right;
  const uint64_t limit = uint64_t(gib * double(1ull << 30));
  const int64_t t0 = 1'700'000'000'000'000'000;
  const int64_t pair_dt = int64_t(1e9 / pair_hz), imu_dt = int64_t(1e9 / imu_hz);
  int64_t next_pair = t0, next_imu = t0;
  uint64_t frames = 0;
  const auto wall0 = Clock::now();
  for (;;) {
    if (next_imu <= next_pair) {
      msg::Imu m;
      m.header().stamp(stamp(next_imu));
      m.linear_acceleration().z(9.81);
      m.angular_velocity().x(1e-3 * double(frames % 100));
      for (uint16_t ch : {imu1, imu2}) {
        m.header().frame_id(ch == imu1 ? "i1" : "i2");
        const auto cdr = core::encode_cdr(m);
        w.write(ch, uint64_t(next_imu), cdr.data(), cdr.size());
      }
      next_imu += imu_dt;
      continue;
    }
    const int dx = int(frames % 600), dy = int((frames / 3) % 400);
    cv::randn(noise, 0, 3);
    cv::add(scene(cv::Rect(dx, dy, 720, 480)), noise, left, cv::noArray(), CV_8U);
    cv::add(scene(cv::Rect(std::min(dx + 40, 720), dy, 720, 480)), noise, right, cv::noArray(), CV_8U);
    msg::StereoImagePair p;
    p.header().stamp(stamp(next_pair));
    p.header().frame_id("c1");
    p.stamp_left(stamp(next_pair));
    p.stamp_right(stamp(next_pair));
    p.left(core::to_image_msg(left, next_pair, "c1"));
    p.right(core::to_image_msg(right, next_pair, "c2"));
    const auto cdr = core::encode_cdr(p);
    w.write(pair_ch, uint64_t(next_pair), cdr.data(), cdr.size());
    next_pair += pair_dt;
    ++frames;
    if (frames % 64 == 0 && std::filesystem::file_size(file) >= limit) break;
  }
  w.close();
  const double s = std::chrono::duration<double>(Clock::now() - wall0).count();
  std::printf("wrote %s: %.2f GiB, %llu pairs (%.0f s of flight), %s, %.1f s\n", file.c_str(),
              double(std::filesystem::file_size(file)) / double(1ull << 30), (unsigned long long)frames,
              double(next_pair - t0) * 1e-9, compression.c_str(), s);
  return 0;
}

int read(const std::string& file) {
  const long before = vm_hwm_kib();
  const auto wall0 = Clock::now();
  record::Playback pb(file, record::PlaybackOptions{{}, 0.0, std::numeric_limits<double>::infinity(), 0.0, false});
  record::PlaybackItem item;
  uint64_t n = 0, bytes = 0, checksum = 0;
  while (pb.next(item)) {
    ++n;
    bytes += item.message.data.size();
    checksum += item.message.data.empty() ? 0 : item.message.data.back();
  }
  const double s = std::chrono::duration<double>(Clock::now() - wall0).count();
  struct rusage ru {};
  ::getrusage(RUSAGE_SELF, &ru);
  const double gib = double(std::filesystem::file_size(file)) / double(1ull << 30);
  std::printf("read %s: %llu messages, %.2f GiB of payload from a %.2f GiB file in %.2f s wall (%.2f s/GiB), "
              "%.2f s CPU (%.2f s/GiB), peak RSS %.1f MiB (%.1f MiB before opening) [checksum %llu]\n",
              file.c_str(), (unsigned long long)n, double(bytes) / double(1ull << 30), gib, s, s / gib, cpu_s(ru),
              cpu_s(ru) / gib, double(vm_hwm_kib()) / 1024.0, double(before) / 1024.0, (unsigned long long)checksum);
  return 0;
}

int rss(const std::vector<std::string>& cmd) {
  if (cmd.empty()) throw std::runtime_error("rss needs a command after --");
  const auto wall0 = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : cmd) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    std::perror("execvp");
    ::_exit(127);
  }
  int status = 0;
  struct rusage ru {};
  if (::wait4(pid, &status, 0, &ru) != pid) throw std::runtime_error("wait4 failed");
  const double s = std::chrono::duration<double>(Clock::now() - wall0).count();
  std::printf("%s: %.2f s wall, %.2f s CPU, peak RSS %.1f MiB, exit %d\n", cmd[0].c_str(), s, cpu_s(ru),
              double(ru.ru_maxrss) / 1024.0,
              WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "rss") {  // everything after it (and an optional --) is the command
    std::vector<std::string> cmd(argv + 2, argv + argc);
    if (!cmd.empty() && cmd[0] == "--") cmd.erase(cmd.begin());
    try {
      return rss(cmd);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_mcap: %s\n", e.what());
      return 1;
    }
  }
  CLI::App app("MCAP streaming benchmark: write a large recording, replay it, report peak RSS");
  app.require_subcommand(1);
  std::string file, compression = "zstd";
  double gib = 2.0, pair_hz = 20.0, imu_hz = 200.0;
  auto* w = app.add_subcommand("write", "write a recording of image pairs and IMU samples");
  w->add_option("file", file)->required();
  w->add_option("--gb", gib, "file size in GiB")->capture_default_str();
  w->add_option("--compression", compression)->capture_default_str();
  w->add_option("--pair-hz", pair_hz)->capture_default_str();
  w->add_option("--imu-hz", imu_hz)->capture_default_str();
  auto* r = app.add_subcommand("read", "replay through Playback at rate 0; time and peak RSS");
  r->add_option("file", file)->required()->check(CLI::ExistingFile);
  app.add_subcommand("rss", "rss -- COMMAND [ARGS...]: run a command; its wall time and peak RSS");
  CLI11_PARSE(app, argc, argv);
  try {
    if (*w) return write(file, gib, compression, pair_hz, imu_hz);
    if (*r) return read(file);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_mcap: %s\n", e.what());
    return 1;
  }
}
