#include "flexstereo/vision/features.hpp"

#include <algorithm>

#include <opencv2/flann.hpp>

namespace flexstereo::vision {

FeatureExtractor::FeatureExtractor(const VisionOptions& o) {
  switch (o.feature) {
    case FeatureType::kOrb:
      detector_ = cv::ORB::create(o.max_features, static_cast<float>(o.orb_scale_factor), o.orb_levels,
                                  o.orb_patch_size, 0, 2, cv::ORB::HARRIS_SCORE, o.orb_patch_size,
                                  o.orb_fast_threshold);
      binary_ = true;
      break;
    case FeatureType::kSift:
      detector_ = cv::SIFT::create(o.max_features, 3, o.sift_contrast_threshold);
      binary_ = false;
      break;
    case FeatureType::kAkaze:
      detector_ = cv::AKAZE::create(cv::AKAZE::DESCRIPTOR_MLDB, 0, 3, static_cast<float>(o.akaze_threshold));
      binary_ = true;
      break;
  }
}

FeatureSet FeatureExtractor::detect(const cv::Mat& image) const {
  FeatureSet f;
  detector_->detectAndCompute(image, cv::noArray(), f.keypoints, f.descriptors);
  return f;
}

FeatureMatcher::FeatureMatcher(const VisionOptions& o, bool binary)
    : ratio_(o.ratio), cross_check_(o.cross_check) {
  if (o.matcher == MatcherType::kFlann) {
    // LSH for binary descriptors, randomised KD-trees for float ones (FLANN's usual choices).
    if (binary) {
      matcher_ = cv::makePtr<cv::FlannBasedMatcher>(cv::makePtr<cv::flann::LshIndexParams>(12, 20, 2),
                                                    cv::makePtr<cv::flann::SearchParams>(32));
    } else {
      matcher_ = cv::makePtr<cv::FlannBasedMatcher>(cv::makePtr<cv::flann::KDTreeIndexParams>(4),
                                                    cv::makePtr<cv::flann::SearchParams>(32));
    }
  } else {
    matcher_ = cv::BFMatcher::create(binary ? cv::NORM_HAMMING : cv::NORM_L2, false);
  }
}

std::vector<cv::DMatch> FeatureMatcher::match(const FeatureSet& a, const FeatureSet& b) const {
  std::vector<cv::DMatch> out;
  if (a.keypoints.size() < 2 || b.keypoints.size() < 2) return out;
  std::vector<std::vector<cv::DMatch>> knn;
  matcher_->knnMatch(a.descriptors, b.descriptors, knn, 2);
  for (const auto& nn : knn) {
    if (nn.size() < 2) continue;  // LSH may return fewer than k
    if (nn[0].distance <= ratio_ * nn[1].distance) out.push_back(nn[0]);
  }
  if (!cross_check_ || out.empty()) return out;
  // Mutual check only for the b rows that survived the ratio test: a fraction of a full reverse pass.
  std::vector<int> rows;
  rows.reserve(out.size());
  for (const cv::DMatch& m : out) rows.push_back(m.trainIdx);
  std::sort(rows.begin(), rows.end());
  rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
  cv::Mat sub(static_cast<int>(rows.size()), b.descriptors.cols, b.descriptors.type());
  for (size_t i = 0; i < rows.size(); ++i) b.descriptors.row(rows[i]).copyTo(sub.row(static_cast<int>(i)));
  std::vector<cv::DMatch> rev;
  matcher_->match(sub, a.descriptors, rev);
  std::vector<int> back(b.keypoints.size(), -1);  // best a-index of every checked b row
  for (const cv::DMatch& m : rev) back[rows[m.queryIdx]] = m.trainIdx;
  std::vector<cv::DMatch> mutual;
  mutual.reserve(out.size());
  for (const cv::DMatch& m : out) {
    if (back[m.trainIdx] == m.queryIdx) mutual.push_back(m);
  }
  return mutual;
}

}  // namespace flexstereo::vision
