#pragma once
// MCAP (https://mcap.dev/spec) writer and reader. Chunked, indexed files with a summary section; the reader
// also recovers files cut short (no summary/footer) by scanning complete chunks in order.
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace flexstereo::record {

enum class Compression { none, lz4, zstd };
/// "none" | "lz4" | "zstd" (throws naming the value otherwise); to_string gives the MCAP name ("" for none).
Compression parse_compression(const std::string& name);
std::string to_string(Compression c);

struct WriterOptions {
  std::string profile = "ros2";
  std::string library = "flexstereo";
  Compression compression = Compression::zstd;
  std::size_t chunk_size = 1 << 20;  ///< uncompressed bytes of records after which a chunk is closed
  int zstd_level = 3;                ///< ZSTD_compress level (3 = zstd's default speed/ratio trade)
  bool fsync_chunks = false;         ///< fsync after every chunk: survives power loss, costs latency
};

struct Schema {
  uint16_t id = 0;
  std::string name, encoding, data;
};
struct Channel {
  uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};
struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0, publish_time = 0;  ///< ns
  std::vector<uint8_t> data;
};
struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  uint64_t message_start_time = 0, message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

/// Writes one MCAP file. Schema and Channel records go to the data section as they are added (so a
/// truncated file still knows every channel); messages are buffered into chunks.
class Writer {
 public:
  explicit Writer(const std::string& path, WriterOptions options = {});
  ~Writer();  ///< closes (errors swallowed; call close() to see them)
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  uint16_t add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                       const std::map<std::string, std::string>& metadata = {});
  void write(uint16_t channel_id, uint64_t log_time, uint64_t publish_time, const uint8_t* data,
             std::size_t size, uint32_t sequence = 0);
  /// Write the open chunk now (bounds what a power loss can take on slow topics).
  void flush_chunk();
  /// Flush the open chunk, write data end, summary and footer. Idempotent.
  void close();
  const std::string& path() const { return path_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
};

/// What a reader found about one chunk (file offset and length of the whole Chunk record).
struct ChunkInfo {
  uint64_t offset = 0, length = 0, message_start_time = 0, message_end_time = 0, uncompressed_size = 0;
  std::string compression;
};

struct MessageView {
  const Channel& channel;
  const Schema* schema;  ///< null for schema id 0
  const Message& message;
};

/// Reads a whole MCAP file. Uses the summary (chunk indexes) when footer and summary are intact, else scans
/// records from the start and stops at the first incomplete one (a recording cut short).
class Reader {
 public:
  explicit Reader(const std::string& path);
  const std::string& profile() const { return profile_; }
  bool has_summary() const { return has_summary_; }
  bool truncated() const { return truncated_; }  ///< no valid footer: recovered by scanning
  const std::map<uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<uint16_t, Channel>& channels() const { return channels_; }
  const std::vector<ChunkInfo>& chunks() const { return chunks_; }
  /// From the summary, or counted while scanning.
  const Statistics& statistics() const { return stats_; }
  /// All messages, sorted by log_time (ties keep file order). Chunk CRCs are checked.
  std::vector<Message> read_messages() const;
  /// The messages of one chunk of chunks(), in file order (its CRC checked; throws naming file and offset).
  std::vector<Message> chunk_messages(const ChunkInfo& c) const;
  const std::string& path() const { return path_; }
  void for_each(const std::function<void(const MessageView&)>& fn) const;

 private:
  void scan();
  bool read_summary();
  std::vector<uint8_t> chunk_records(const ChunkInfo& c) const;

  std::string path_, profile_;
  std::vector<uint8_t> file_;
  bool has_summary_ = false, truncated_ = false;
  std::map<uint16_t, Schema> schemas_;
  std::map<uint16_t, Channel> channels_;
  std::vector<ChunkInfo> chunks_;
  Statistics stats_;
};

}  // namespace flexstereo::record
