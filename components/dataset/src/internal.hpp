#pragma once
// Shared by the dataset sources only.
#include <filesystem>
#include <string>
#include <vector>

#include "flexstereo/dataset/dataset.hpp"
#include "flexstereo/imageio/image_io.hpp"

namespace flexstereo::dataset::detail {

inline std::string join_path(const std::string& a, const std::string& b) {
  return (std::filesystem::path(a) / b).string();
}

struct CsvRow {
  int line = 0;
  std::vector<std::string> cells;
};
/// Non-comment rows; throws DatasetError naming file:line when a row has fewer than min_cols cells.
std::vector<CsvRow> read_csv(const std::string& path, size_t min_cols);
int64_t parse_int64(const std::string& path, const CsvRow& r, size_t col);
double parse_double(const std::string& path, const CsvRow& r, size_t col);
/// Pose rows "t, px, py, pz, qw, qx, qy, qz[, more...]".
std::vector<StampedPose> read_pose_rows(const std::string& path, size_t min_cols);
void write_text(const std::string& path, const std::string& text);
/// An image file through imageio; its errors (which name the file and the reason) as DatasetError.
cv::Mat read_image(const std::string& path, imageio::ReadMode mode);

}  // namespace flexstereo::dataset::detail
