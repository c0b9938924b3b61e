/* Deterministic sample contents shared (by convention, see interop_pattern.hpp) by the Cyclone peer and
 * the Fast DDS test: the k-th number written in field order is seed*1000 + k (cast to the field type; bytes
 * mod 256), strings are fixed per seed, images are 720x480 mono8 (step 720, little endian) with
 * data[i] = (i*31 + k) mod 256 for the image's own pattern value k.
 * One walker both fills (check = 0) and checks (check = 1, first mismatch kept in `bad`). */
#ifndef FLEXSTEREO_CYCLONE_PATTERN_H
#define FLEXSTEREO_CYCLONE_PATTERN_H
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "flexstereo_msgs/msg/dds_/BaselineEstimate_.h"
#include "flexstereo_msgs/msg/dds_/StereoImagePair_.h"
#include "sensor_msgs/msg/dds_/Imu_.h"

typedef struct {
  long seed, k;
  int check;
  char bad[160];
} pat_t;

static long pat_next(pat_t* p) { return p->seed * 1000 + p->k++; }
static void pat_fail(pat_t* p, const char* what) {
  if (!p->bad[0]) snprintf(p->bad, sizeof p->bad, "%s (pattern value #%ld)", what, p->k - 1);
}
#define PAT_NUM(p, lv, T)                                  \
  do {                                                     \
    T v_ = (T)pat_next(p);                                 \
    if ((p)->check) {                                      \
      if ((lv) != v_) pat_fail(p, #lv);                    \
    } else {                                               \
      (lv) = v_;                                           \
    }                                                      \
  } while (0)
#define PAT_CONST(p, lv, v)   \
  do {                        \
    if ((p)->check) {         \
      if ((lv) != (v)) pat_fail(p, #lv); \
    } else {                  \
      (lv) = (v);             \
    }                         \
  } while (0)
#define PAT_BYTE(p, lv) PAT_NUM(p, lv, uint8_t) /* (uint8_t) of a long == mod 256 */
#define PAT_ARR(p, a, n, T) \
  for (size_t i_ = 0; i_ < (n); ++i_) PAT_NUM(p, (a)[i_], T)

static void pat_str(pat_t* p, char** s, const char* value, const char* what) {
  if (p->check) {
    if (!*s || strcmp(*s, value) != 0) pat_fail(p, what);
  } else {
    *s = dds_string_dup(value);
  }
}
static void pat_frame(pat_t* p, char** s, const char* what) {
  char buf[32];
  snprintf(buf, sizeof buf, "frame_%ld", p->seed);
  pat_str(p, s, buf, what);
}

static void pat_time(pat_t* p, builtin_interfaces_msg_dds__Time_* t) {
  PAT_NUM(p, t->sec, int32_t);
  PAT_NUM(p, t->nanosec, uint32_t);
}
static void pat_header(pat_t* p, std_msgs_msg_dds__Header_* h) {
  pat_time(p, &h->stamp);
  pat_frame(p, &h->frame_id, "header.frame_id");
}
static void pat_vec3(pat_t* p, geometry_msgs_msg_dds__Vector3_* v) {
  PAT_NUM(p, v->x, double);
  PAT_NUM(p, v->y, double);
  PAT_NUM(p, v->z, double);
}
static void pat_quat(pat_t* p, geometry_msgs_msg_dds__Quaternion_* q) {
  PAT_NUM(p, q->x, double);
  PAT_NUM(p, q->y, double);
  PAT_NUM(p, q->z, double);
  PAT_NUM(p, q->w, double);
}
static void pat_pwc(pat_t* p, geometry_msgs_msg_dds__PoseWithCovariance_* c) {
  PAT_NUM(p, c->pose.position.x, double);
  PAT_NUM(p, c->pose.position.y, double);
  PAT_NUM(p, c->pose.position.z, double);
  pat_quat(p, &c->pose.orientation);
  PAT_ARR(p, c->covariance, 36, double);
}

static void pat_imu(pat_t* p, sensor_msgs_msg_dds__Imu_* m) {
  pat_header(p, &m->header);
  pat_quat(p, &m->orientation);
  PAT_ARR(p, m->orientation_covariance, 9, double);
  pat_vec3(p, &m->angular_velocity);
  PAT_ARR(p, m->angular_velocity_covariance, 9, double);
  pat_vec3(p, &m->linear_acceleration);
  PAT_ARR(p, m->linear_acceleration_covariance, 9, double);
}

static void pat_baseline(pat_t* p, flexstereo_msgs_msg_dds__BaselineEstimate_* m) {
  pat_header(p, &m->header);
  pat_pwc(p, &m->pose_c1_c2);
  pat_pwc(p, &m->pose_i1_i2);
  pat_vec3(p, &m->v);
  pat_vec3(p, &m->omega_i1);
  pat_vec3(p, &m->omega_i2);
  PAT_BYTE(p, m->sources);
  PAT_BYTE(p, m->status);
  PAT_NUM(p, m->nis_vision, double);
  PAT_NUM(p, m->max_sigma_rot_rad, double);
  PAT_NUM(p, m->max_sigma_pos_m, double);
  PAT_NUM(p, m->imu_rejected, uint32_t);
  PAT_NUM(p, m->vision_rejected, uint32_t);
  PAT_NUM(p, m->resets, uint32_t);
  pat_str(p, &m->mode, "full", "mode");
}

enum { PAT_W = 720, PAT_H = 480 };
static void pat_image(pat_t* p, sensor_msgs_msg_dds__Image_* m, const char* what) {
  pat_header(p, &m->header);
  PAT_CONST(p, m->height, PAT_H);
  PAT_CONST(p, m->width, PAT_W);
  pat_str(p, &m->encoding, "mono8", what);
  PAT_CONST(p, m->is_bigendian, 0);
  PAT_CONST(p, m->step, PAT_W);
  const long k0 = pat_next(p);
  const uint32_t n = PAT_W * PAT_H;
  if (!p->check) {
    m->data._buffer = dds_alloc(n);
    m->data._length = m->data._maximum = n;
    m->data._release = true;
    for (uint32_t i = 0; i < n; ++i) m->data._buffer[i] = (uint8_t)(i * 31u + (unsigned long)k0);
  } else if (m->data._length != n) {
    pat_fail(p, what);
  } else {
    for (uint32_t i = 0; i < n; ++i)
      if (m->data._buffer[i] != (uint8_t)(i * 31u + (unsigned long)k0)) {
        pat_fail(p, what);
        break;
      }
  }
}
static void pat_info(pat_t* p, sensor_msgs_msg_dds__CameraInfo_* m) {
  pat_header(p, &m->header);
  PAT_NUM(p, m->height, uint32_t);
  PAT_NUM(p, m->width, uint32_t);
  pat_str(p, &m->distortion_model, "plumb_bob", "camera_info.distortion_model");
  if (!p->check) {
    m->d._buffer = dds_alloc(5 * sizeof(double));
    m->d._length = m->d._maximum = 5;
    m->d._release = true;
  } else if (m->d._length != 5) {
    pat_fail(p, "camera_info.d size");
    return;
  }
  PAT_ARR(p, m->d._buffer, 5, double);
  PAT_ARR(p, m->k, 9, double);
  PAT_ARR(p, m->r, 9, double);
  PAT_ARR(p, m->p, 12, double);
  PAT_NUM(p, m->binning_x, uint32_t);
  PAT_NUM(p, m->binning_y, uint32_t);
  PAT_NUM(p, m->roi.x_offset, uint32_t);
  PAT_NUM(p, m->roi.y_offset, uint32_t);
  PAT_NUM(p, m->roi.height, uint32_t);
  PAT_NUM(p, m->roi.width, uint32_t);
  if (p->check ? !m->roi.do_rectify : (m->roi.do_rectify = true, 0)) pat_fail(p, "roi.do_rectify");
}
static void pat_pair(pat_t* p, flexstereo_msgs_msg_dds__StereoImagePair_* m) {
  pat_header(p, &m->header);
  pat_time(p, &m->stamp_left);
  pat_time(p, &m->stamp_right);
  pat_image(p, &m->left, "left image");
  pat_image(p, &m->right, "right image");
  pat_info(p, &m->left_info);
  pat_info(p, &m->right_info);
}
#endif
