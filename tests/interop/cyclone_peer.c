/* Cyclone DDS side of the interop test (plain C, types from idlc on the same IDL as Fast DDS).
 * Writes one pattern sample (seed 1) per type on rt/<prefix>/from_cyclone/<type> (reliable,
 * transient-local, so a late Fast DDS reader still gets it), then checks every sample arriving on
 * rt/<prefix>/to_cyclone/<type> against seed 2 and prints "ok <type>" or "FAIL <type>: <field>".
 * It also reads ros_discovery_info (as rmw_cyclonedds does for `ros2 node list`) and prints
 * "graph <namespace> <name> readers=<n> writers=<n>" for every node announced there.
 * Runs until SIGTERM/SIGINT, its parent's death or --lifetime seconds.
 *   interop_cyclone_peer --domain D --prefix P [--lifetime S]
 * Discovery is unicast on loopback (lo usually has no MULTICAST flag; Cyclone would then wait ~7 s). */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <time.h>

#include "cyclone_pattern.h"
#include "dds/dds.h"
#include "rmw_dds_common/msg/dds_/ParticipantEntitiesInfo_.h"

static volatile sig_atomic_t stop_requested = 0;
static void on_signal(int sig) { (void)sig; stop_requested = 1; }

typedef struct {
  const char* name;  /* ROS 2 name, also the topic suffix with '/' -> '_' */
  const dds_topic_descriptor_t* desc;
  size_t size;
  void (*walk)(pat_t*, void*);
  dds_entity_t reader;
} type_case;

static void walk_imu(pat_t* p, void* m) { pat_imu(p, m); }
static void walk_baseline(pat_t* p, void* m) { pat_baseline(p, m); }
static void walk_pair(pat_t* p, void* m) { pat_pair(p, m); }

static dds_entity_t must(dds_entity_t e, const char* what) {
  if (e < 0) {
    fprintf(stderr, "interop_cyclone_peer: %s failed: %s\n", what, dds_strretcode(e));
    exit(1);
  }
  return e;
}

static dds_entity_t topic(dds_entity_t pp, const type_case* t, const char* prefix, const char* dir) {
  char name[256], suffix[64];
  snprintf(suffix, sizeof suffix, "%s", t->name);
  for (char* c = suffix; *c; ++c)
    if (*c == '/') *c = '_';
  snprintf(name, sizeof name, "rt/%s/%s/%s", prefix, dir, suffix);
  return must(dds_create_topic(pp, t->desc, name, NULL, NULL), "dds_create_topic");
}

int main(int argc, char** argv) {
  int domain = -1;
  const char* prefix = NULL;
  long lifetime_s = 120;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!strcmp(argv[i], "--domain")) domain = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--prefix")) prefix = argv[i + 1];
    else if (!strcmp(argv[i], "--lifetime")) lifetime_s = atol(argv[i + 1]);
  }
  if (domain < 0 || !prefix) {
    fprintf(stderr, "usage: %s --domain D --prefix P [--lifetime S]\n", argv[0]);
    return 2;
  }
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);

  /* Unicast discovery on loopback; a 4 MiB receive buffer (if the OS allows) so 690 KB samples do
   * not lose fragments. */
  const char* config =
      "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast></General>"
      "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer Address=\"127.0.0.1\"/></Peers>"
      "</Discovery><Internal><SocketReceiveBufferSize min=\"default\" max=\"4MiB\"/></Internal>"
      "</Domain></CycloneDDS>";
  must(dds_create_domain((dds_domainid_t)domain, config), "dds_create_domain");
  dds_entity_t pp = must(dds_create_participant((dds_domainid_t)domain, NULL, NULL), "dds_create_participant");

  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);

  type_case cases[] = {
      {"sensor_msgs/Imu", &sensor_msgs_msg_dds__Imu__desc, sizeof(sensor_msgs_msg_dds__Imu_), walk_imu, 0},
      {"flexstereo_msgs/BaselineEstimate", &flexstereo_msgs_msg_dds__BaselineEstimate__desc,
       sizeof(flexstereo_msgs_msg_dds__BaselineEstimate_), walk_baseline, 0},
      {"flexstereo_msgs/StereoImagePair", &flexstereo_msgs_msg_dds__StereoImagePair__desc,
       sizeof(flexstereo_msgs_msg_dds__StereoImagePair_), walk_pair, 0},
  };
  const int n = (int)(sizeof cases / sizeof cases[0]);
  dds_entity_t ws = must(dds_create_waitset(pp), "dds_create_waitset");
  for (int i = 0; i < n; ++i) {
    type_case* t = &cases[i];
    dds_entity_t w = must(dds_create_writer(pp, topic(pp, t, prefix, "from_cyclone"), qos, NULL), "dds_create_writer");
    void* sample = dds_alloc(t->size);
    pat_t p = {1, 0, 0, ""};
    t->walk(&p, sample);
    must(dds_write(w, sample), "dds_write");
    dds_sample_free(sample, t->desc, DDS_FREE_ALL);
    t->reader = must(dds_create_reader(pp, topic(pp, t, prefix, "to_cyclone"), qos, NULL), "dds_create_reader");
    dds_entity_t rc = must(dds_create_readcondition(t->reader, DDS_ANY_STATE), "dds_create_readcondition");
    must(dds_waitset_attach(ws, rc, (dds_attach_t)i), "dds_waitset_attach");
  }
  /* ros_discovery_info: reliable, transient local, keep last 1 per writer (rmw's QoS). */
  dds_entity_t graph = must(dds_create_reader(pp, must(dds_create_topic(pp, &rmw_dds_common_msg_dds__ParticipantEntitiesInfo__desc,
                                                                        "ros_discovery_info", NULL, NULL),
                                                       "dds_create_topic"),
                                              qos, NULL),
                            "dds_create_reader");
  dds_entity_t graph_rc = must(dds_create_readcondition(graph, DDS_ANY_STATE), "dds_create_readcondition");
  must(dds_waitset_attach(ws, graph_rc, (dds_attach_t)n), "dds_waitset_attach");
  dds_delete_qos(qos);
  printf("ready\n");
  fflush(stdout);

  const dds_time_t deadline = dds_time() + DDS_SECS(lifetime_s);
  while (!stop_requested && dds_time() < deadline) {
    dds_attach_t fired[4];
    const dds_return_t k = dds_waitset_wait(ws, fired, 4, DDS_MSECS(200));
    for (dds_return_t j = 0; j < k; ++j) {
      if (fired[j] == (dds_attach_t)n) {
        void* samples[1] = {NULL};
        dds_sample_info_t info;
        while (dds_take(graph, samples, &info, 1, 1) == 1) {
          const rmw_dds_common_msg_dds__ParticipantEntitiesInfo_* pi = samples[0];
          if (info.valid_data) {
            for (uint32_t q = 0; q < pi->node_entities_info_seq._length; ++q) {
              const rmw_dds_common_msg_dds__NodeEntitiesInfo_* node = &pi->node_entities_info_seq._buffer[q];
              printf("graph %s %s readers=%u writers=%u\n", node->node_namespace, node->node_name,
                     node->reader_gid_seq._length, node->writer_gid_seq._length);
            }
            fflush(stdout);
          }
          dds_return_loan(graph, samples, 1);
          samples[0] = NULL;
        }
        continue;
      }
      type_case* t = &cases[fired[j]];
      void* samples[1] = {NULL};
      dds_sample_info_t info;
      while (dds_take(t->reader, samples, &info, 1, 1) == 1) {
        if (info.valid_data) {
          pat_t p = {2, 0, 1, ""};
          t->walk(&p, samples[0]);
          if (p.bad[0]) printf("FAIL %s: %s\n", t->name, p.bad);
          else printf("ok %s\n", t->name);
          fflush(stdout);
        }
        dds_return_loan(t->reader, samples, 1);
        samples[0] = NULL;
      }
    }
  }
  dds_delete(pp);
  return 0;
}
