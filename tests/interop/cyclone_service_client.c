/* A ROS 2 service client the way rmw_cyclonedds is one: requests on rq/<service>Request and replies on
 * rr/<service>Reply, each payload starting with the request header {uint64 client id, int64 sequence
 * number} (rmw_cyclonedds/Trigger_wire.idl), replies told apart by that header only. Calls a
 * std_srvs/srv/Trigger service and prints one line per reply:
 *   "reply seq=<n> success=<0|1> message=<text>"
 * Usage: interop_cyclone_service_client --domain D --service /ns/node/name [--calls N] [--timeout S]
 * Exit 0 when every call was answered, 1 on a timeout or a reply to someone else. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>

#include "dds/dds.h"
#include "Trigger_wire.h"

static dds_entity_t must(dds_entity_t e, const char* what) {
  if (e < 0) {
    fprintf(stderr, "%s: %s\n", what, dds_strretcode(e));
    exit(2);
  }
  return e;
}

int main(int argc, char** argv) {
  int domain = -1, calls = 3;
  const char* service = NULL;
  double timeout_s = 20.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!strcmp(argv[i], "--domain")) domain = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--service")) service = argv[i + 1];
    else if (!strcmp(argv[i], "--calls")) calls = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--timeout")) timeout_s = atof(argv[i + 1]);
  }
  if (domain < 0 || !service || service[0] != '/') {
    fprintf(stderr, "usage: %s --domain D --service /ns/node/name [--calls N] [--timeout S]\n", argv[0]);
    return 2;
  }
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  /* As cyclone_peer.c: unicast discovery on loopback. */
  const char* config =
      "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast></General>"
      "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer Address=\"127.0.0.1\"/></Peers>"
      "</Discovery></Domain></CycloneDDS>";
  must(dds_create_domain((dds_domainid_t)domain, config), "dds_create_domain");
  dds_entity_t pp = must(dds_create_participant((dds_domainid_t)domain, NULL, NULL), "dds_create_participant");

  char rq[512], rr[512];
  snprintf(rq, sizeof rq, "rq%sRequest", service);
  snprintf(rr, sizeof rr, "rr%sReply", service);
  /* rmw_qos_profile_services_default: reliable, volatile, keep last 10. */
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 10);
  dds_entity_t writer = must(
      dds_create_writer(pp, must(dds_create_topic(pp, &std_srvs_srv_dds__Trigger_Request__desc, rq, NULL, NULL), "topic rq"),
                        qos, NULL),
      "dds_create_writer");
  dds_entity_t reader = must(
      dds_create_reader(pp, must(dds_create_topic(pp, &std_srvs_srv_dds__Trigger_Response__desc, rr, NULL, NULL), "topic rr"),
                        qos, NULL),
      "dds_create_reader");
  dds_delete_qos(qos);

  /* Wait for the service: its request reader and reply writer. */
  const dds_time_t deadline = dds_time() + (dds_time_t)(timeout_s * 1e9);
  for (;;) {
    dds_publication_matched_status_t pm;
    dds_subscription_matched_status_t sm;
    dds_get_publication_matched_status(writer, &pm);
    dds_get_subscription_matched_status(reader, &sm);
    if (pm.current_count > 0 && sm.current_count > 0) break;
    if (dds_time() > deadline) {
      fprintf(stderr, "service %s not found\n", service);
      return 1;
    }
    dds_sleepfor(DDS_MSECS(10));
  }

  /* Any 8 bytes identify this client (rmw_cyclonedds derives them from its writer's GUID). */
  const uint64_t client_id = 0x5ca1ab1e00c0ffeeull;
  dds_entity_t ws = must(dds_create_waitset(pp), "dds_create_waitset");
  dds_entity_t rc = must(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
  must(dds_waitset_attach(ws, rc, 0), "dds_waitset_attach");
  int answered = 0;
  for (int seq = 1; seq <= calls; ++seq) {
    std_srvs_srv_dds__Trigger_Request_ req = {client_id, seq, 0};
    must(dds_write(writer, &req), "dds_write");
    int got = 0;
    while (!got) {
      if (dds_waitset_wait_until(ws, NULL, 0, deadline) <= 0) {
        fprintf(stderr, "no reply to call %d\n", seq);
        return 1;
      }
      void* samples[1] = {NULL};
      dds_sample_info_t info;
      while (dds_take(reader, samples, &info, 1, 1) == 1) {
        const std_srvs_srv_dds__Trigger_Response_* r = samples[0];
        if (info.valid_data) {
          if (r->client_id != client_id) {
            fprintf(stderr, "reply with client id %llx, not ours\n", (unsigned long long)r->client_id);
            return 1;
          }
          if (r->sequence_number == seq) {
            printf("reply seq=%lld success=%d message=%s\n", (long long)r->sequence_number, r->success ? 1 : 0,
                   r->message ? r->message : "");
            fflush(stdout);
            got = 1;
            ++answered;
          }
        }
        dds_return_loan(reader, samples, 1);
      }
    }
  }
  dds_delete(pp);
  return answered == calls ? 0 : 1;
}
