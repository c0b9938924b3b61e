// Single-channel float TIFF through libtiff. Errors and warnings go to per-handle handlers
// (TIFFOpenOptions), so nothing reaches stderr and concurrent readers do not share state.
#include <tiffio.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "internal.hpp"

namespace flexstereo::imageio {
namespace {

constexpr size_t kMessageSize = 256;

/// The first error libtiff reported on one handle.
struct TiffError {
  std::string message;
  std::string text(const char* fallback) const { return message.empty() ? fallback : message; }
};

int on_error(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* e = static_cast<TiffError*>(user);
  if (e->message.empty()) {
    char what[kMessageSize];
    std::vsnprintf(what, sizeof(what), fmt, ap);
    e->message = module ? std::string(module) + ": " + what : std::string(what);
  }
  return 1;  // handled: libtiff's global handler (stderr) is not called
}

// Unknown tags and the like: the samples we read are unaffected.
int on_warning(TIFF*, void*, const char*, const char*, va_list) { return 1; }

class Options {
 public:
  explicit Options(TiffError* err) : o_(TIFFOpenOptionsAlloc()) {
    if (!o_) throw ImageError("libtiff: out of memory");
    TIFFOpenOptionsSetErrorHandlerExtR(o_, on_error, err);
    TIFFOpenOptionsSetWarningHandlerExtR(o_, on_warning, nullptr);
  }
  Options(const Options&) = delete;
  Options& operator=(const Options&) = delete;
  ~Options() { TIFFOpenOptionsFree(o_); }
  TIFFOpenOptions* get() const { return o_; }

 private:
  TIFFOpenOptions* o_;
};

class Handle {
 public:
  explicit Handle(TIFF* t) : t_(t) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (t_) TIFFClose(t_);
  }
  TIFF* get() const { return t_; }

 private:
  TIFF* t_;
};

// ---- libtiff client procedures over a byte buffer (read-only) ------------------------------------

struct Memory {
  const uint8_t* data;
  uint64_t size;
  uint64_t pos;
};

tmsize_t mem_read(thandle_t h, void* out, tmsize_t n) {
  auto* m = static_cast<Memory*>(h);
  if (n <= 0 || m->pos >= m->size) return 0;
  const uint64_t k = std::min<uint64_t>(uint64_t(n), m->size - m->pos);
  std::memcpy(out, m->data + m->pos, size_t(k));
  m->pos += k;
  return tmsize_t(k);
}

tmsize_t mem_write(thandle_t, void*, tmsize_t) { return 0; }

toff_t mem_seek(thandle_t h, toff_t off, int whence) {
  auto* m = static_cast<Memory*>(h);
  uint64_t base = 0;
  if (whence == SEEK_CUR) base = m->pos;
  if (whence == SEEK_END) base = m->size;
  // Offsets are unsigned; a "negative" one wraps around and lands far beyond the end, where reads return 0.
  m->pos = base + off;
  return m->pos;
}

int mem_close(thandle_t) { return 0; }
toff_t mem_size(thandle_t h) { return static_cast<Memory*>(h)->size; }
int mem_map(thandle_t, void**, toff_t*) { return 0; }
void mem_unmap(thandle_t, void*, toff_t) {}

}  // namespace

namespace detail {

cv::Mat decode_tiff(const uint8_t* data, size_t size, ReadMode mode, const std::string& name) {
  TiffError err;
  const Options opts(&err);
  Memory mem{data, size, 0};
  // "m": no memory mapping, the client procedures above do the reading.
  const Handle tif(TIFFClientOpenExt(name.c_str(), "rm", &mem, mem_read, mem_write, mem_seek, mem_close, mem_size,
                                     mem_map, mem_unmap, opts.get()));
  if (!tif.get()) fail(name, "corrupt TIFF: " + err.text("cannot read the header"));
  uint32_t width = 0, height = 0;
  uint16_t spp = 1, bps = 1, format = SAMPLEFORMAT_UINT;
  if (!TIFFGetField(tif.get(), TIFFTAG_IMAGEWIDTH, &width) || !TIFFGetField(tif.get(), TIFFTAG_IMAGELENGTH, &height)) {
    fail(name, "corrupt TIFF: no image size");
  }
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_BITSPERSAMPLE, &bps);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLEFORMAT, &format);
  if (spp != 1 || bps != 32 || format != SAMPLEFORMAT_IEEEFP) {
    fail(name, "unsupported TIFF (" + std::to_string(spp) + " sample(s) of " + std::to_string(bps) + " bits, " +
                   (format == SAMPLEFORMAT_IEEEFP ? "float" : "integer") + "): only single-channel 32-bit float is read");
  }
  if (TIFFIsTiled(tif.get())) fail(name, "unsupported TIFF: tiled (only strips are read)");
  if (mode == ReadMode::kGrayscale) fail(name, "a float TIFF has no 8-bit grayscale form");
  check_size(name, "TIFF", width, height);
  cv::Mat m(int(height), int(width), CV_32FC1);
  if (TIFFScanlineSize64(tif.get()) != uint64_t(m.cols) * sizeof(float)) fail(name, "corrupt TIFF: inconsistent row size");
  for (int r = 0; r < m.rows; ++r) {
    if (TIFFReadScanline(tif.get(), m.ptr(r), uint32_t(r), 0) < 0) {
      fail(name, "corrupt or truncated TIFF at row " + std::to_string(r) + ": " + err.text("read error"));
    }
  }
  return m;
}

}  // namespace detail

void write_float_tiff(const std::string& path, const cv::Mat& image) {
  using detail::fail;
  if (image.empty() || image.type() != CV_32FC1) {
    fail(path, "a float TIFF needs a non-empty CV_32FC1 image, not " + cv::typeToString(image.type()));
  }
  TiffError err;
  const Options opts(&err);
  const Handle tif(TIFFOpenExt(path.c_str(), "w", opts.get()));
  if (!tif.get()) fail(path, "cannot create TIFF: " + err.text("open failed"));
  TIFF* t = tif.get();
  const bool tagged = TIFFSetField(t, TIFFTAG_IMAGEWIDTH, uint32_t(image.cols)) &&
                      TIFFSetField(t, TIFFTAG_IMAGELENGTH, uint32_t(image.rows)) &&
                      TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, uint16_t(1)) &&
                      TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, uint16_t(32)) &&
                      TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, uint16_t(SAMPLEFORMAT_IEEEFP)) &&
                      TIFFSetField(t, TIFFTAG_PHOTOMETRIC, uint16_t(PHOTOMETRIC_MINISBLACK)) &&
                      TIFFSetField(t, TIFFTAG_PLANARCONFIG, uint16_t(PLANARCONFIG_CONTIG)) &&
                      // Uncompressed: exact, and the fastest to write and read back.
                      TIFFSetField(t, TIFFTAG_COMPRESSION, uint16_t(COMPRESSION_NONE)) &&
                      TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(t, 0));
  if (!tagged) fail(path, "cannot write TIFF tags: " + err.text("libtiff refused a tag"));
  std::vector<float> row(size_t(image.cols));  // libtiff may byte-swap the buffer it is given in place
  for (int r = 0; r < image.rows; ++r) {
    std::memcpy(row.data(), image.ptr(r), row.size() * sizeof(float));
    if (TIFFWriteScanline(t, row.data(), uint32_t(r), 0) < 0) {
      fail(path, "cannot write TIFF row " + std::to_string(r) + ": " + err.text("write error"));
    }
  }
  if (!TIFFFlush(t)) fail(path, "cannot write TIFF: " + err.text("flush failed"));
}

}  // namespace flexstereo::imageio
