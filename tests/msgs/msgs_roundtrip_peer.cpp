// Echo peer of the round-trip test: for every message type, takes samples from <prefix>/ping/<type> and
// writes them back unchanged to <prefix>/pong/<type>. Runs until SIGTERM/SIGINT, its parent's death or
// --lifetime seconds (so a crashed test never leaves it behind).
//   msgs_roundtrip_peer --domain D --prefix P [--lifetime S]
#include <sys/prctl.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <list>
#include <memory>

#include "dds_test_util.hpp"
#include "msgs_types.hpp"
#include "topics.hpp"

namespace {
using namespace msgs_test;

class EchoBase : public fdds::DataReaderListener {
 public:
  ~EchoBase() override = default;
};

template <class T, class PubSubType>
class Echo : public EchoBase {
 public:
  Echo(Participant& p, const std::string& prefix, const char* ros_name) {
    writer_ = p.writer<PubSubType>(topic_name(prefix, "pong", ros_name));
    p.reader<PubSubType>(topic_name(prefix, "ping", ros_name), this);
  }
  void on_data_available(fdds::DataReader* r) override {
    T sample;
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      if (info.valid_data) writer_->write(&sample);
  }

 private:
  fdds::DataWriter* writer_ = nullptr;
};
}  // namespace

int main(int argc, char** argv) {
  int domain = -1;
  std::string prefix;
  long lifetime_s = 120;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--domain")) domain = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--prefix")) prefix = argv[i + 1];
    else if (!std::strcmp(argv[i], "--lifetime")) lifetime_s = std::atol(argv[i + 1]);
  }
  if (domain < 0 || prefix.empty()) {
    std::fprintf(stderr, "usage: %s --domain D --prefix P [--lifetime S]\n", argv[0]);
    return 2;
  }
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);  // before DDS threads start: they inherit the mask

  try {
    Participant p({domain});
    std::list<std::unique_ptr<EchoBase>> echoes;  // listeners outlive their readers (deleted with p)
#define MSGS_ECHO(T, PST, NAME) echoes.push_back(std::make_unique<Echo<T, PST>>(p, prefix, NAME));
    MSGS_FOR_EACH_TYPE(MSGS_ECHO)
#undef MSGS_ECHO
    std::printf("ready\n");
    std::fflush(stdout);
    const timespec limit{lifetime_s, 0};
    sigtimedwait(&stop, nullptr, &limit);
    p.get()->delete_contained_entities();  // stop callbacks before the listeners go away
  } catch (const std::exception& e) {
    std::fprintf(stderr, "msgs_roundtrip_peer: %s\n", e.what());
    return 1;
  }
  return 0;
}
