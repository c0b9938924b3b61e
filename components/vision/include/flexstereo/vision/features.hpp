#pragma once
// Keypoints + descriptors and their matching (ratio test, cross-check) for one stereo pair.
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "flexstereo/vision/options.hpp"

namespace flexstereo::vision {

struct FeatureSet {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  // one row per keypoint
};

/// Detects and describes with the configured detector (ORB, SIFT or AKAZE).
class FeatureExtractor {
 public:
  explicit FeatureExtractor(const VisionOptions& options);
  /// `image` must be CV_8UC1 and non-empty (checked by the caller).
  FeatureSet detect(const cv::Mat& image) const;
  /// Hamming descriptors (ORB, AKAZE) vs float descriptors (SIFT).
  bool binary() const { return binary_; }

 private:
  cv::Ptr<cv::Feature2D> detector_;
  bool binary_ = true;
};

/// Matches a (query, left image) to b (train, right image): Lowe ratio test on the two nearest
/// neighbours, then, if enabled, a mutual-best check against b -> a. DMatch::queryIdx indexes a.
class FeatureMatcher {
 public:
  FeatureMatcher(const VisionOptions& options, bool binary);
  std::vector<cv::DMatch> match(const FeatureSet& a, const FeatureSet& b) const;

 private:
  cv::Ptr<cv::DescriptorMatcher> matcher_;
  double ratio_;
  bool cross_check_;
};

}  // namespace flexstereo::vision
