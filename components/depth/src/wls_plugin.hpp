#pragma once
// The WLS post-filter (post_filter: wls) lives in a plugin, libflexstereo_depth_wls.so, loaded on first
// use: OpenCV contrib's ximgproc links imgcodecs and, through it, GDAL, poppler, OpenEXR and more, which
// would double the runtime image for one optional mode. A build or an image without the plugin refuses
// the mode with the reason; everything else is unaffected.
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <string>

namespace flexstereo::depth::wls {

/// ximgproc's right matcher and DisparityWLSFilter for one left matcher.
class Filter {
 public:
  virtual ~Filter() = default;
  /// From the left view's 16× fixed-point disparities of (L, R): the filtered disparities and the
  /// filter's confidence (CV_32F, 0…255).
  virtual void run(const cv::Mat& L, const cv::Mat& R, const cv::Mat& left_disp, cv::Mat& filtered,
                   cv::Mat& confidence) = 0;
};

using CreateFn = Filter* (*)(const cv::Ptr<cv::StereoMatcher>& left_matcher, double lambda, double sigma_color,
                             int lrc_threshold);
constexpr const char* kCreateSymbol = "flexstereo_depth_wls_create";
constexpr const char* kPluginFile = "libflexstereo_depth_wls.so";

/// The plugin's factory, loaded once (thread-safe); nullptr with `why` (the paths tried, dlerror) when
/// it is not there. Searched: $FLEXSTEREO_DEPTH_WLS_PLUGIN, <executable dir>/../lib/flexstereo/, the
/// build tree it was built in.
CreateFn load(std::string* why);

}  // namespace flexstereo::depth::wls
