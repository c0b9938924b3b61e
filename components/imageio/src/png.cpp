// PNG through libpng. libpng reports errors by longjmp to a setjmp point; each setjmp here sits in a
// function whose locals are all trivially destructible (no destructor is skipped by the jump), and the
// libpng structs are owned by RAII holders outside those functions.
#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <utility>

#include "internal.hpp"

namespace flexstereo::imageio::detail {
namespace {

constexpr size_t kMessageSize = 256;

/// The error_fn's message, kept until the setjmp function has returned.
struct PngError {
  char message[kMessageSize] = "unknown libpng error";
};

[[noreturn]] void on_error(png_structp png, png_const_charp msg) {
  auto* e = static_cast<PngError*>(png_get_error_ptr(png));
  std::snprintf(e->message, sizeof(e->message), "%s", msg);
  png_longjmp(png, 1);
}

// Warnings are about ancillary chunks (an sRGB profile, a bad text chunk); the pixels are unaffected.
void on_warning(png_structp, png_const_charp) {}

// ---- reading --------------------------------------------------------------------------------------

struct PngSource {
  const uint8_t* data;
  size_t size;
  size_t pos;
};

void read_bytes(png_structp png, png_bytep out, size_t n) {
  auto* s = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > s->size - s->pos) png_error(png, "truncated file");
  std::memcpy(out, s->data + s->pos, n);
  s->pos += n;
}

struct ReadStructs {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ReadStructs() = default;
  ReadStructs(const ReadStructs&) = delete;
  ReadStructs& operator=(const ReadStructs&) = delete;
  ~ReadStructs() { png_destroy_read_struct(&png, info ? &info : nullptr, nullptr); }
};

struct PngLayout {
  png_uint_32 width, height;
  int bit_depth, color_type;
  bool transparency;  // a tRNS chunk
};

bool read_header(png_structp png, png_infop info, PngLayout* out) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  out->width = png_get_image_width(png, info);
  out->height = png_get_image_height(png, info);
  out->bit_depth = png_get_bit_depth(png, info);
  out->color_type = png_get_color_type(png, info);
  out->transparency = png_get_valid(png, info, PNG_INFO_tRNS) != 0;
  return true;
}

/// Sets up libpng's transforms to produce `channels` samples of `wide` (16-bit) or 8-bit depth in
/// OpenCV's order, then reports the resulting row size.
bool set_transforms(png_structp png, png_infop info, const PngLayout& l, int channels, bool wide, size_t* row_bytes) {
  if (setjmp(png_jmpbuf(png))) return false;
  if (l.bit_depth == 16) {
    if (wide) {
      png_set_swap(png);  // PNG is big-endian; cv::Mat holds native (little-endian) samples
    } else {
      png_set_strip_16(png);
    }
  }
  if (channels == 4) {
    png_set_tRNS_to_alpha(png);
  } else {
    png_set_strip_alpha(png);
  }
  if (l.color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (!(l.color_type & PNG_COLOR_MASK_COLOR) && l.bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  const bool colour_file = (l.color_type & PNG_COLOR_MASK_COLOR) != 0;
  if (channels > 1) {
    if (colour_file) {
      png_set_bgr(png);
    } else {
      png_set_gray_to_rgb(png);
    }
  } else if (colour_file) {
    // Rec. 601 luma, the weights cv::imread(IMREAD_GRAYSCALE) gives libpng: same pixels as before.
    png_set_rgb_to_gray(png, PNG_ERROR_ACTION_NONE, 0.299, 0.587);
  }
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  *row_bytes = png_get_rowbytes(png, info);
  return true;
}

bool read_rows(png_structp png, png_infop info, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  png_read_end(png, info);
  return true;
}

// ---- writing --------------------------------------------------------------------------------------

struct PngSink {
  std::vector<uint8_t>* out;
};

void write_bytes(png_structp png, png_bytep data, size_t n) {
  auto* s = static_cast<PngSink*>(png_get_io_ptr(png));
  bool grown = true;
  try {
    s->out->insert(s->out->end(), data, data + n);
  } catch (const std::bad_alloc&) {
    grown = false;
  }
  if (!grown) png_error(png, "out of memory");  // outside the catch block: longjmp must not leave one
}

void flush_bytes(png_structp) {}

struct WriteStructs {
  png_structp png = nullptr;
  png_infop info = nullptr;
  WriteStructs() = default;
  WriteStructs(const WriteStructs&) = delete;
  WriteStructs& operator=(const WriteStructs&) = delete;
  ~WriteStructs() { png_destroy_write_struct(&png, info ? &info : nullptr); }
};

struct PngImage {
  png_uint_32 width, height;
  int bit_depth, color_type, compression_level;
  bool bgr;
  png_bytepp rows;
};

bool write_image(png_structp png, png_infop info, const PngImage& im) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, im.width, im.height, im.bit_depth, im.color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, im.compression_level);
  png_write_info(png, info);
  if (im.bgr) png_set_bgr(png);
  if (im.bit_depth == 16) png_set_swap(png);
  png_write_image(png, im.rows);
  png_write_end(png, info);
  return true;
}

}  // namespace

cv::Mat decode_png(const uint8_t* data, size_t size, ReadMode mode, const std::string& name) {
  PngError err;
  ReadStructs s;
  s.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, on_error, on_warning);
  if (s.png) s.info = png_create_info_struct(s.png);
  if (!s.png || !s.info) fail(name, "cannot create a PNG decoder (out of memory)");
  PngSource src{data, size, 0};
  png_set_read_fn(s.png, &src, read_bytes);

  PngLayout l{};
  if (!read_header(s.png, s.info, &l)) fail(name, std::string("corrupt PNG: ") + err.message);
  check_size(name, "PNG", l.width, l.height);
  int channels = 1;
  if (mode == ReadMode::kUnchanged) {
    const bool alpha = (l.color_type & PNG_COLOR_MASK_ALPHA) ||
                       (l.transparency && (l.color_type & PNG_COLOR_MASK_COLOR));
    if (alpha) {
      channels = 4;
    } else if (l.color_type & PNG_COLOR_MASK_COLOR) {
      channels = 3;
    }
  }
  const bool wide = mode == ReadMode::kUnchanged && l.bit_depth == 16;
  size_t row_bytes = 0;
  if (!set_transforms(s.png, s.info, l, channels, wide, &row_bytes)) fail(name, std::string("corrupt PNG: ") + err.message);

  cv::Mat m(int(l.height), int(l.width), CV_MAKETYPE(wide ? CV_16U : CV_8U, channels));
  if (row_bytes != m.cols * m.elemSize()) {
    fail(name, "unsupported PNG layout (bit depth " + std::to_string(l.bit_depth) + ", colour type " +
                   std::to_string(l.color_type) + ")");
  }
  std::vector<png_bytep> rows(size_t(m.rows));
  for (int r = 0; r < m.rows; ++r) rows[size_t(r)] = m.ptr(r);
  if (!read_rows(s.png, s.info, rows.data())) fail(name, std::string("corrupt PNG: ") + err.message);
  return m;
}

}  // namespace flexstereo::imageio::detail

namespace flexstereo::imageio {

std::vector<uint8_t> encode_png(const cv::Mat& image, int compression_level) {
  using detail::fail;
  const int depth = image.depth(), cn = image.channels();
  if (image.empty() || (depth != CV_8U && depth != CV_16U) || (cn != 1 && cn != 3 && cn != 4) ||
      (depth == CV_16U && cn == 4)) {
    fail("encode_png", image.empty() ? std::string("cannot write an empty image as PNG")
                                     : "cannot write a " + cv::typeToString(image.type()) +
                                           " image as PNG (8-bit 1/3/4 or 16-bit 1/3 channels)");
  }
  if (compression_level < 0 || compression_level > 9) {
    fail("encode_png", "compression level " + std::to_string(compression_level) + " outside 0..9");
  }
  detail::check_size("encode_png", "PNG", image.cols, image.rows);
  detail::PngError err;
  detail::WriteStructs s;
  s.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, detail::on_error, detail::on_warning);
  if (s.png) s.info = png_create_info_struct(s.png);
  if (!s.png || !s.info) fail("encode_png", "cannot create a PNG encoder (out of memory)");
  std::vector<uint8_t> out;
  detail::PngSink sink{&out};
  png_set_write_fn(s.png, &sink, detail::write_bytes, detail::flush_bytes);

  std::vector<png_bytep> rows(size_t(image.rows));
  for (int r = 0; r < image.rows; ++r) rows[size_t(r)] = const_cast<png_bytep>(image.ptr(r));  // libpng only reads them
  const int colour_type = cn == 1 ? PNG_COLOR_TYPE_GRAY : cn == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGB_ALPHA;
  const detail::PngImage im{png_uint_32(image.cols), png_uint_32(image.rows), depth == CV_16U ? 16 : 8, colour_type,
                            compression_level, cn > 1, rows.data()};
  if (!detail::write_image(s.png, s.info, im)) fail("encode_png", std::string("libpng: ") + err.message);
  return out;
}

}  // namespace flexstereo::imageio
