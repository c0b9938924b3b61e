#include <pthread.h>
#include <signal.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/launch.hpp"

namespace flexstereo::core {

namespace {
std::mutex g_mutex;
std::condition_variable g_cv;
bool g_stop = false;
int g_code = 0;
}  // namespace

void request_shutdown(int exit_code) {
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    if (!g_stop) g_code = exit_code;
    g_stop = true;
  }
  g_cv.notify_all();
}

bool shutdown_requested() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_stop;
}

int wait_for_shutdown() {
  std::unique_lock<std::mutex> lock(g_mutex);
  g_cv.wait(lock, [] { return g_stop; });
  return g_code;
}

void install_signal_handling() {
  static std::once_flag once;
  std::call_once(once, [] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);  // inherited by every thread created later
    std::thread([set] {
      int sig = 0;
      while (sigwait(&set, &sig) == 0) request_shutdown(0);
    }).detach();
  });
}

}  // namespace flexstereo::core
