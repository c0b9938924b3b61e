#pragma once
// TF frame ids of one rig (REP-105 / REP-103; docs/messages.md "TF tree"). Every name carries the
// component's frame prefix, by default its namespace (`/flexstereo` -> `flexstereo/i1`), so two rigs
// on one DDS domain never share a frame. The tree:
//   base_link ─(static, if the rig gives T_b_i1)─ i1 ─(static)─ c1_optical_frame ─(/tf, depth)─ c1_rect ─ c2_rect
//                                                 └─(/tf, filter: T_i1_i2)─ i2 ─(static)─ c2_optical_frame
#include <string>

namespace flexstereo::core {

struct Frames {
  std::string prefix;  // "" or ending in '/'

  std::string base() const { return prefix + "base_link"; }
  std::string rig1() const { return prefix + "i1"; }
  std::string rig2() const { return prefix + "i2"; }
  std::string cam1() const { return prefix + "c1_optical_frame"; }
  std::string cam2() const { return prefix + "c2_optical_frame"; }
  std::string rect1() const { return prefix + "c1_rect"; }  // rectified left camera (disparity image)
  std::string rect2() const { return prefix + "c2_rect"; }

  /// `frame_prefix` when given (a trailing '/' is added; "" means bare names), else the namespace
  /// without its leading '/' (`/flexstereo` -> `flexstereo/`, `/` -> ""). Throws std::invalid_argument
  /// on a prefix TF would reject (leading '/', spaces).
  static Frames make(const std::string& ns, const std::string* frame_prefix = nullptr);
};

}  // namespace flexstereo::core
