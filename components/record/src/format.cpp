#include "format.hpp"

#include <fcntl.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>

namespace flexstereo::record {

Compression parse_compression(const std::string& name) {
  if (name == "none" || name.empty()) return Compression::none;
  if (name == "lz4") return Compression::lz4;
  if (name == "zstd") return Compression::zstd;
  throw std::runtime_error("mcap: unknown compression '" + name + "' (expected none, lz4 or zstd)");
}

std::string to_string(Compression c) {
  return c == Compression::lz4 ? "lz4" : c == Compression::zstd ? "zstd" : "";
}

namespace detail {

uint32_t crc32(const uint8_t* data, std::size_t size, uint32_t crc) {
  // zlib's CRC-32 is the IEEE polynomial MCAP specifies; feed it in pieces below uInt's range.
  uLong c = crc;
  while (size > 0) {
    const auto k = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    c = ::crc32(c, data, k);
    data += k;
    size -= k;
  }
  return static_cast<uint32_t>(c);
}

void Out::map(const std::map<std::string, std::string>& m) {
  Out body;
  for (const auto& [k, v] : m) { body.str(k); body.str(v); }
  u<uint32_t>(uint32_t(body.b.size()));
  raw(body.b.data(), body.b.size());
}

std::map<std::string, std::string> In::map() {
  const auto len = u<uint32_t>();
  need(len);
  In body{p + pos, len};
  pos += len;
  std::map<std::string, std::string> m;
  while (body.left() > 0) { auto k = body.str(); m[k] = body.str(); }
  return m;
}

File::File(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error("mcap: cannot open " + path + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    const int e = errno;
    ::close(fd_);
    throw std::runtime_error("mcap: cannot open " + path + ": " + (e ? std::strerror(e) : "not a regular file"));
  }
  size_ = uint64_t(st.st_size);
  ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);  // chunks are read front to back; a hint only
}

File::~File() {
  if (fd_ >= 0) ::close(fd_);
}

void File::read(uint64_t offset, void* out, std::size_t n) const {
  auto* p = static_cast<uint8_t*>(out);
  while (n > 0) {
    const ssize_t k = ::pread(fd_, p, n, off_t(offset));
    if (k < 0 && errno == EINTR) continue;
    if (k < 0) throw std::runtime_error("mcap: " + path_ + ": read at offset " + std::to_string(offset) + ": " + std::strerror(errno));
    if (k == 0) throw std::runtime_error("mcap: " + path_ + ": file shrank while reading (offset " + std::to_string(offset) + ")");
    p += k;
    offset += uint64_t(k);
    n -= std::size_t(k);
  }
}

std::vector<uint8_t> File::read(uint64_t offset, std::size_t n) const {
  std::vector<uint8_t> out(n);
  read(offset, out.data(), n);
  return out;
}

const uint8_t* Window::at(uint64_t offset, std::size_t n) {
  if (offset >= start_ && offset + n <= start_ + buf_.size()) return buf_.data() + (offset - start_);
  const std::size_t want = std::max(n, cap_);
  const std::size_t k = std::size_t(std::min<uint64_t>(want, f_.size() - offset));
  if (k < n) throw std::runtime_error("mcap: " + f_.path() + ": read past the end of the file");
  buf_.resize(k);
  f_.read(offset, buf_.data(), k);
  start_ = offset;
  return buf_.data();
}

std::vector<uint8_t> record(uint8_t op, const std::vector<uint8_t>& content) {
  Out o;
  o.u<uint8_t>(op);
  o.u<uint64_t>(content.size());
  o.raw(content.data(), content.size());
  return o.b;
}

std::vector<uint8_t> compress(Compression c, const std::vector<uint8_t>& in, int zstd_level) {
  if (c == Compression::none) return in;
  std::vector<uint8_t> out;
  if (c == Compression::zstd) {
    out.resize(ZSTD_compressBound(in.size()));
    const size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), zstd_level);
    if (ZSTD_isError(n)) throw std::runtime_error(std::string("mcap: zstd compress: ") + ZSTD_getErrorName(n));
    out.resize(n);
    return out;
  }
  LZ4F_preferences_t prefs{};
  prefs.frameInfo.contentSize = in.size();
  out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
  const size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
  if (LZ4F_isError(n)) throw std::runtime_error(std::string("mcap: lz4 compress: ") + LZ4F_getErrorName(n));
  out.resize(n);
  return out;
}

namespace {
// The output grows with what the data really decompresses to, up to the declared size, instead of being
// allocated at the declared size up front: a chunk header declaring terabytes costs nothing unless the
// compressed data really holds that much (found by tests/fuzz/fuzz_mcap). A declared size within what the
// compressed bytes can plausibly expand to (kPlausibleRatio, which real chunks stay far below) is allocated
// at once, so ordinary chunks decompress in one pass without regrowing.
constexpr std::size_t kFirstOutputBytes = 64 * 1024;
constexpr uint64_t kPlausibleRatio = 128;

uint64_t first_output(std::size_t compressed, uint64_t declared) {
  return std::min<uint64_t>(declared, std::max<uint64_t>(kFirstOutputBytes, kPlausibleRatio * compressed));
}

bool grow(std::vector<uint8_t>& out, uint64_t limit) {
  if (out.size() >= limit) return false;
  const uint64_t next = std::max<uint64_t>(kFirstOutputBytes, 2 * uint64_t(out.size()));
  out.resize(static_cast<std::size_t>(std::min(next, limit)));
  return true;
}

std::vector<uint8_t> unzstd(const uint8_t* in, std::size_t size, uint64_t uncompressed_size) {
  std::vector<uint8_t> out;
  if (first_output(size, uncompressed_size) == uncompressed_size) {
    // One pass into the final buffer with this thread's reused context (no window buffer, no copy).
    thread_local std::unique_ptr<ZSTD_DCtx, size_t (*)(ZSTD_DCtx*)> dctx(ZSTD_createDCtx(), &ZSTD_freeDCtx);
    if (!dctx) throw std::runtime_error("zstd: cannot create a decompression context");
    out.resize(static_cast<std::size_t>(uncompressed_size));
    const size_t n = ZSTD_decompressDCtx(dctx.get(), out.data(), out.size(), in, size);
    if (ZSTD_isError(n))
      throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n) + " (chunk declares " +
                               std::to_string(uncompressed_size) + " bytes)");
    if (n != uncompressed_size)
      throw std::runtime_error("zstd chunk does not decompress to its declared " + std::to_string(uncompressed_size) +
                               " bytes");
    return out;
  }
  std::unique_ptr<ZSTD_DStream, size_t (*)(ZSTD_DStream*)> ds(ZSTD_createDStream(), &ZSTD_freeDStream);
  if (!ds) throw std::runtime_error("zstd: cannot create a decompression stream");
  ZSTD_initDStream(ds.get());
  ZSTD_inBuffer ib{in, size, 0};
  std::size_t pos = 0;
  for (;;) {
    if (pos == out.size() && !grow(out, uncompressed_size)) break;
    ZSTD_outBuffer ob{out.data(), out.size(), pos};
    const size_t ret = ZSTD_decompressStream(ds.get(), &ob, &ib);
    if (ZSTD_isError(ret)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(ret));
    pos = ob.pos;
    if (ret == 0 || (ib.pos == ib.size && ob.pos < ob.size)) break;  // frame done, or input used up
  }
  if (pos != uncompressed_size || ib.pos != ib.size)
    throw std::runtime_error("zstd chunk does not decompress to its declared " + std::to_string(uncompressed_size) +
                             " bytes");
  return out;
}

std::vector<uint8_t> unlz4(const uint8_t* in, std::size_t size, uint64_t uncompressed_size) {
  LZ4F_dctx* raw = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION)))
    throw std::runtime_error("lz4: cannot create context");
  std::unique_ptr<LZ4F_dctx, LZ4F_errorCode_t (*)(LZ4F_dctx*)> ctx(raw, &LZ4F_freeDecompressionContext);
  std::vector<uint8_t> out(static_cast<std::size_t>(first_output(size, uncompressed_size)));
  std::size_t in_pos = 0, out_pos = 0;
  size_t ret = 1;
  while (ret != 0 && in_pos < size) {
    if (out_pos == out.size() && !grow(out, uncompressed_size)) break;
    size_t src = size - in_pos, dst = out.size() - out_pos;
    ret = LZ4F_decompress(ctx.get(), out.data() + out_pos, &dst, in + in_pos, &src, nullptr);
    if (LZ4F_isError(ret)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(ret));
    in_pos += src;
    out_pos += dst;
    if (src == 0 && dst == 0) break;
  }
  if (out_pos != uncompressed_size || ret != 0)
    throw std::runtime_error("lz4 chunk does not decompress to its declared " + std::to_string(uncompressed_size) +
                             " bytes");
  return out;
}
}  // namespace

std::vector<uint8_t> decompress(const std::string& compression, const uint8_t* in, std::size_t size,
                                uint64_t uncompressed_size) {
  if (compression.empty()) {
    if (size != uncompressed_size) throw std::runtime_error("uncompressed chunk size mismatch");
    return {in, in + size};
  }
  if (compression == "zstd") return unzstd(in, size, uncompressed_size);
  if (compression == "lz4") return unlz4(in, size, uncompressed_size);
  throw std::runtime_error("unsupported chunk compression '" + compression + "'");
}

}  // namespace detail
}  // namespace flexstereo::record
