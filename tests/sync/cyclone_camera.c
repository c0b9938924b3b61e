/* A ROS 2 stereo camera + IMU driver as seen on the wire, on Cyclone DDS (plain C, types from idlc on
 * the ROS 2 definitions): replays a script of frames and IMU samples in real time as
 *   rt/<ns>/left/image_raw, rt/<ns>/left/camera_info   sensor_msgs/Image + CameraInfo, RELIABLE writers
 *                                                       (a driver on ROS's default QoS)
 *   rt/<ns>/right/image_raw, rt/<ns>/right/camera_info  the same, BEST_EFFORT writers (sensor_data QoS)
 *   rt/<ns>/imu1, rt/<ns>/imu2                          sensor_msgs/Imu, BEST_EFFORT
 * Script lines (text):  camera <0|1> <w> <h> <fx> <fy> <cx> <cy>
 *                       imu <t_ns> <1|2> <wx> <wy> <wz> <ax> <ay> <az>
 *                       frame <t_ns> <left.raw> <right.raw>      (8-bit grey, w*h bytes each)
 * Images are sent in the chosen encodings (the grey scene replicated to rgb8/bgr8, scaled to mono16,
 * or sampled through a Bayer mosaic, which for a grey scene is the grey image itself).
 *   cyclone_camera --domain D --ns NS --script FILE [--left-encoding E] [--right-encoding E]
 *       [--right-offset-ns N] [--drop-right-every K] [--wait-readers-s S] [--start-delay-s S] [--rate R]
 * (--rate: stamp seconds per wall second, default 1).
 * Prints "ready" once every writer has a matched reader, "sent frames=<n> imu=<n>" and "done" at the end.
 * Discovery is unicast on loopback, as in tests/interop. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <time.h>

#include "dds/dds.h"
#include "sensor_msgs/msg/dds_/CameraInfo_.h"
#include "sensor_msgs/msg/dds_/Image_.h"
#include "sensor_msgs/msg/dds_/Imu_.h"

static volatile sig_atomic_t stop_requested = 0;
static void on_signal(int sig) { (void)sig; stop_requested = 1; }

static dds_entity_t must(dds_entity_t e, const char* what) {
  if (e < 0) {
    fprintf(stderr, "cyclone_camera: %s failed: %s\n", what, dds_strretcode(e));
    exit(1);
  }
  return e;
}

typedef struct {
  unsigned w, h;
  double fx, fy, cx, cy;
} camera_t;

static void set_stamp(std_msgs_msg_dds__Header_* h, long long t_ns, const char* frame) {
  h->stamp.sec = (int32_t)(t_ns / 1000000000LL);
  h->stamp.nanosec = (uint32_t)(t_ns % 1000000000LL);
  h->frame_id = (char*)frame;
}

static void sleep_until(dds_time_t t) {
  const dds_time_t now = dds_time();
  if (t > now) dds_sleepfor(t - now);
}

/* Fills `m` (data buffer owned by the caller, freed after writing) from a grey image. */
static uint8_t* encode(const uint8_t* grey, const camera_t* c, const char* encoding, sensor_msgs_msg_dds__Image_* m) {
  const size_t n = (size_t)c->w * c->h;
  size_t bpp = 1;
  if (!strcmp(encoding, "rgb8") || !strcmp(encoding, "bgr8")) bpp = 3;
  else if (!strcmp(encoding, "mono16")) bpp = 2;
  uint8_t* out = malloc(n * bpp);
  for (size_t i = 0; i < n; ++i) {
    if (bpp == 3) out[3 * i] = out[3 * i + 1] = out[3 * i + 2] = grey[i];
    else if (bpp == 2) { /* little endian, full 16-bit range */
      const unsigned v = grey[i] * 257u;
      out[2 * i] = (uint8_t)(v & 0xff);
      out[2 * i + 1] = (uint8_t)(v >> 8);
    } else out[i] = grey[i]; /* mono8, or a Bayer mosaic of a grey scene */
  }
  m->height = c->h;
  m->width = c->w;
  m->encoding = (char*)encoding;
  m->is_bigendian = 0;
  m->step = (uint32_t)(c->w * bpp);
  m->data._buffer = out;
  m->data._length = m->data._maximum = (uint32_t)(n * bpp);
  m->data._release = false;
  return out;
}

static void fill_info(sensor_msgs_msg_dds__CameraInfo_* m, const camera_t* c, double d[5]) {
  memset(d, 0, 5 * sizeof(double));
  m->height = c->h;
  m->width = c->w;
  m->distortion_model = "plumb_bob";
  m->d._buffer = d;
  m->d._length = m->d._maximum = 5;
  m->d._release = false;
  const double k[9] = {c->fx, 0, c->cx, 0, c->fy, c->cy, 0, 0, 1};
  const double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double p[12] = {c->fx, 0, c->cx, 0, 0, c->fy, c->cy, 0, 0, 0, 1, 0};
  memcpy(m->k, k, sizeof k);
  memcpy(m->r, r, sizeof r);
  memcpy(m->p, p, sizeof p);
}

static uint8_t* read_raw(const char* path, size_t n) {
  FILE* f = fopen(path, "rb");
  if (!f) {
    fprintf(stderr, "cyclone_camera: cannot open %s\n", path);
    exit(1);
  }
  uint8_t* b = malloc(n);
  if (fread(b, 1, n, f) != n) {
    fprintf(stderr, "cyclone_camera: %s is shorter than %zu bytes\n", path, n);
    exit(1);
  }
  fclose(f);
  return b;
}

int main(int argc, char** argv) {
  int domain = -1;
  const char *ns = NULL, *script = NULL, *enc[2] = {"mono8", "mono8"};
  long long right_offset_ns = 0;
  long drop_right_every = 0;
  double wait_readers_s = 30, start_delay_s = 1.0, rate = 1.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!strcmp(argv[i], "--domain")) domain = atoi(argv[i + 1]);
    else if (!strcmp(argv[i], "--ns")) ns = argv[i + 1];
    else if (!strcmp(argv[i], "--script")) script = argv[i + 1];
    else if (!strcmp(argv[i], "--left-encoding")) enc[0] = argv[i + 1];
    else if (!strcmp(argv[i], "--right-encoding")) enc[1] = argv[i + 1];
    else if (!strcmp(argv[i], "--right-offset-ns")) right_offset_ns = atoll(argv[i + 1]);
    else if (!strcmp(argv[i], "--drop-right-every")) drop_right_every = atol(argv[i + 1]);
    else if (!strcmp(argv[i], "--wait-readers-s")) wait_readers_s = atof(argv[i + 1]);
    else if (!strcmp(argv[i], "--start-delay-s")) start_delay_s = atof(argv[i + 1]);
    else if (!strcmp(argv[i], "--rate")) rate = atof(argv[i + 1]);
    else {
      fprintf(stderr, "cyclone_camera: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  if (domain < 0 || !ns || !script || !(rate > 0)) {
    fprintf(stderr, "usage: %s --domain D --ns NS --script FILE [options] (see the source)\n", argv[0]);
    return 2;
  }
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);

  const char* config =
      "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast></General>"
      "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer Address=\"127.0.0.1\"/></Peers>"
      "</Discovery><Internal><SocketReceiveBufferSize min=\"default\" max=\"4MiB\"/></Internal>"
      "</Domain></CycloneDDS>";
  must(dds_create_domain((dds_domainid_t)domain, config), "dds_create_domain");
  dds_entity_t pp = must(dds_create_participant((dds_domainid_t)domain, NULL, NULL), "dds_create_participant");

  dds_qos_t* reliable = dds_create_qos();
  dds_qset_reliability(reliable, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(reliable, DDS_HISTORY_KEEP_LAST, 5);
  dds_qos_t* best_effort = dds_create_qos();
  dds_qset_reliability(best_effort, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(best_effort, DDS_HISTORY_KEEP_LAST, 5);

  char name[256];
  const char* side[2] = {"left", "right"};
  dds_entity_t w_image[2], w_info[2], w_imu[2];
  for (int s = 0; s < 2; ++s) {
    dds_qos_t* q = s == 0 ? reliable : best_effort;
    snprintf(name, sizeof name, "rt/%s/%s/image_raw", ns, side[s]);
    w_image[s] = must(dds_create_writer(pp, must(dds_create_topic(pp, &sensor_msgs_msg_dds__Image__desc, name, NULL, NULL), "topic"), q, NULL), "writer");
    snprintf(name, sizeof name, "rt/%s/%s/camera_info", ns, side[s]);
    w_info[s] = must(dds_create_writer(pp, must(dds_create_topic(pp, &sensor_msgs_msg_dds__CameraInfo__desc, name, NULL, NULL), "topic"), q, NULL), "writer");
    snprintf(name, sizeof name, "rt/%s/imu%d", ns, s + 1);
    w_imu[s] = must(dds_create_writer(pp, must(dds_create_topic(pp, &sensor_msgs_msg_dds__Imu__desc, name, NULL, NULL), "topic"), best_effort, NULL), "writer");
  }
  dds_delete_qos(reliable);
  dds_delete_qos(best_effort);

  /* Wait until every writer is matched (the pipeline has started), then give it a moment. */
  const dds_time_t wait_end = dds_time() + (dds_duration_t)(wait_readers_s * 1e9);
  for (;;) {
    int all = 1;
    for (int s = 0; s < 2; ++s) {
      dds_entity_t ws[3] = {w_image[s], w_info[s], w_imu[s]};
      for (int k = 0; k < 3; ++k) {
        dds_publication_matched_status_t st;
        must(dds_get_publication_matched_status(ws[k], &st), "matched status");
        if (st.current_count == 0) all = 0;
      }
    }
    if (all) break;
    if (stop_requested || dds_time() > wait_end) {
      fprintf(stderr, "cyclone_camera: not every topic has a reader after %.0f s\n", wait_readers_s);
      return 1;
    }
    dds_sleepfor(DDS_MSECS(50));
  }
  printf("ready\n");
  fflush(stdout);
  dds_sleepfor((dds_duration_t)(start_delay_s * 1e9));

  FILE* f = fopen(script, "r");
  if (!f) {
    fprintf(stderr, "cyclone_camera: cannot open %s\n", script);
    return 1;
  }
  camera_t cam[2];
  memset(cam, 0, sizeof cam);
  char line[4096];
  long frames = 0, imus = 0;
  int have_t0 = 0;
  long long t0 = 0;
  const dds_time_t wall0 = dds_time();
  while (!stop_requested && fgets(line, sizeof line, f)) {
    char kind[16];
    if (sscanf(line, "%15s", kind) != 1) continue;
    if (!strcmp(kind, "camera")) {
      int c;
      camera_t k;
      if (sscanf(line, "camera %d %u %u %lf %lf %lf %lf", &c, &k.w, &k.h, &k.fx, &k.fy, &k.cx, &k.cy) != 7 || c < 0 || c > 1) {
        fprintf(stderr, "cyclone_camera: bad line: %s", line);
        return 1;
      }
      cam[c] = k;
      continue;
    }
    long long t_ns = 0;
    if (sscanf(line, "%*s %lld", &t_ns) != 1) continue;
    if (!have_t0) {
      t0 = t_ns;
      have_t0 = 1;
    }
    sleep_until(wall0 + (dds_time_t)((double)(t_ns - t0) / rate));
    if (!strcmp(kind, "imu")) {
      int rig;
      double v[6];
      if (sscanf(line, "imu %*s %d %lf %lf %lf %lf %lf %lf", &rig, &v[0], &v[1], &v[2], &v[3], &v[4], &v[5]) != 7) continue;
      sensor_msgs_msg_dds__Imu_ m;
      memset(&m, 0, sizeof m);
      set_stamp(&m.header, t_ns, rig == 1 ? "i1" : "i2");
      m.orientation.w = 1.0;
      m.orientation_covariance[0] = -1.0; /* no orientation estimate */
      m.angular_velocity.x = v[0];
      m.angular_velocity.y = v[1];
      m.angular_velocity.z = v[2];
      m.linear_acceleration.x = v[3];
      m.linear_acceleration.y = v[4];
      m.linear_acceleration.z = v[5];
      must(dds_write(w_imu[rig == 1 ? 0 : 1], &m), "dds_write imu");
      ++imus;
    } else if (!strcmp(kind, "frame")) {
      char path[2][2048];
      if (sscanf(line, "frame %*s %2047s %2047s", path[0], path[1]) != 2) continue;
      for (int s = 0; s < 2; ++s) {
        if (s == 1 && drop_right_every > 0 && frames % drop_right_every == drop_right_every - 1) continue;
        const long long t = t_ns + (s == 1 ? right_offset_ns : 0);
        const char* frame_id = s == 0 ? "left_camera_optical_frame" : "right_camera_optical_frame";
        double d[5];
        sensor_msgs_msg_dds__CameraInfo_ info;
        memset(&info, 0, sizeof info);
        set_stamp(&info.header, t, frame_id);
        fill_info(&info, &cam[s], d);
        must(dds_write(w_info[s], &info), "dds_write camera_info");
        uint8_t* grey = read_raw(path[s], (size_t)cam[s].w * cam[s].h);
        sensor_msgs_msg_dds__Image_ img;
        memset(&img, 0, sizeof img);
        set_stamp(&img.header, t, frame_id);
        uint8_t* buf = encode(grey, &cam[s], enc[s], &img);
        must(dds_write(w_image[s], &img), "dds_write image");
        free(buf);
        free(grey);
      }
      ++frames;
    }
  }
  fclose(f);
  printf("sent frames=%ld imu=%ld\ndone\n", frames, imus);
  fflush(stdout);
  dds_sleepfor(DDS_MSECS(500)); /* let the last reliable samples be acknowledged */
  dds_delete(pp);
  return 0;
}
