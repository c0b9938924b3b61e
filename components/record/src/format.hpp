#pragma once
// MCAP wire primitives (little-endian, uint32-length strings/maps), opcodes, CRC32 and chunk codecs.
#include <cstdint>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexstereo/record/mcap.hpp"

namespace flexstereo::record::detail {

inline constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
enum Op : uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
  kMessageIndex = 0x07, kChunkIndex = 0x08, kAttachment = 0x09, kAttachmentIndex = 0x0A, kStatistics = 0x0B,
  kMetadata = 0x0C, kMetadataIndex = 0x0D, kSummaryOffset = 0x0E, kDataEnd = 0x0F
};
inline constexpr std::size_t kRecordPrefix = 9;   // opcode + uint64 length
inline constexpr std::size_t kFooterRecord = 29;  // prefix + 8 + 8 + 4

uint32_t crc32(const uint8_t* data, std::size_t size, uint32_t crc = 0);

/// Appends MCAP primitives to a byte vector.
struct Out {
  std::vector<uint8_t> b;
  template <typename T> void u(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i) b.push_back(static_cast<uint8_t>(uint64_t(v) >> (8 * i)));
  }
  void raw(const void* p, std::size_t n) { auto c = static_cast<const uint8_t*>(p); b.insert(b.end(), c, c + n); }
  void str(const std::string& s) { u<uint32_t>(uint32_t(s.size())); raw(s.data(), s.size()); }
  void map(const std::map<std::string, std::string>& m);
};

/// Bounds-checked cursor over a record's content; throws Truncated when it runs out.
struct Truncated : std::runtime_error { using std::runtime_error::runtime_error; };
struct In {
  const uint8_t* p;
  std::size_t n, pos = 0;
  void need(std::size_t k) const { if (n - pos < k) throw Truncated("record shorter than its fields"); }
  template <typename T> T u() {
    need(sizeof(T));
    uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= uint64_t(p[pos + i]) << (8 * i);
    pos += sizeof(T);
    return static_cast<T>(v);
  }
  std::string str() { auto k = u<uint32_t>(); need(k); std::string s(reinterpret_cast<const char*>(p + pos), k); pos += k; return s; }
  std::map<std::string, std::string> map();
  std::size_t left() const { return n - pos; }
};

/// A file opened for reading at offsets (pread: no shared position, so const readers may be used from
/// several threads). Nothing is buffered here; callers read what they need.
class File {
 public:
  explicit File(const std::string& path);  ///< throws "mcap: cannot open PATH: reason"
  ~File();
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  uint64_t size() const { return size_; }
  /// Exactly n bytes at offset into out (throws naming the file on a short read or an I/O error).
  void read(uint64_t offset, void* out, std::size_t n) const;
  std::vector<uint8_t> read(uint64_t offset, std::size_t n) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
  uint64_t size_ = 0;
};

/// Forward reads through a File with a read-ahead window, for the record scan (many small records).
class Window {
 public:
  explicit Window(const File& f, std::size_t size = 1 << 20) : f_(f), cap_(size) {}
  /// n bytes at offset (offset + n <= file size): a pointer valid until the next call.
  const uint8_t* at(uint64_t offset, std::size_t n);

 private:
  const File& f_;
  std::size_t cap_;
  uint64_t start_ = 0;
  std::vector<uint8_t> buf_;
};

/// Record with the 9-byte prefix.
std::vector<uint8_t> record(uint8_t op, const std::vector<uint8_t>& content);

std::vector<uint8_t> compress(Compression c, const std::vector<uint8_t>& in, int zstd_level);
/// Throws (message without file name; callers add it) on codec error or size mismatch.
std::vector<uint8_t> decompress(const std::string& compression, const uint8_t* in, std::size_t size,
                                uint64_t uncompressed_size);

}  // namespace flexstereo::record::detail
