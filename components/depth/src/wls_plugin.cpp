// The plugin itself (linked with OpenCV ximgproc): see wls_plugin.hpp.
#include "wls_plugin.hpp"

#include <opencv2/ximgproc/disparity_filter.hpp>

namespace {

class XimgprocFilter final : public flexstereo::depth::wls::Filter {
 public:
  XimgprocFilter(const cv::Ptr<cv::StereoMatcher>& left, double lambda, double sigma_color, int lrc)
      : filter_(cv::ximgproc::createDisparityWLSFilter(left)), right_(cv::ximgproc::createRightMatcher(left)) {
    filter_->setLambda(lambda);
    filter_->setSigmaColor(sigma_color);
    filter_->setLRCthresh(lrc);
  }
  void run(const cv::Mat& L, const cv::Mat& R, const cv::Mat& left_disp, cv::Mat& filtered, cv::Mat& confidence) override {
    right_->compute(R, L, right_disp_);
    filter_->filter(left_disp, L, filtered, right_disp_);
    confidence = filter_->getConfidenceMap();
  }

 private:
  cv::Ptr<cv::ximgproc::DisparityWLSFilter> filter_;
  cv::Ptr<cv::StereoMatcher> right_;
  cv::Mat right_disp_;
};

}  // namespace

extern "C" __attribute__((visibility("default"))) flexstereo::depth::wls::Filter* flexstereo_depth_wls_create(
    const cv::Ptr<cv::StereoMatcher>& left_matcher, double lambda, double sigma_color, int lrc_threshold) {
  return new XimgprocFilter(left_matcher, lambda, sigma_color, lrc_threshold);
}
