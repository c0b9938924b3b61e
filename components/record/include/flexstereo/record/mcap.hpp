#pragma once
// MCAP (https://mcap.dev/spec) writer and streaming reader. Chunked, indexed files with a summary section;
// the reader holds the summary and one chunk at a time (not the file), seeks through the chunk index, and
// recovers files cut short (no summary/footer) by a forward scan of their complete records.
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace flexstereo::record {
namespace detail {
class File;
}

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
/// A Metadata record: a named string map (rosbag2 writes one named "rosbag2").
struct Metadata {
  std::string name;
  std::map<std::string, std::string> metadata;
};
/// Where a Metadata record is (offset and length of the whole record, as the MetadataIndex record says).
struct MetadataIndex {
  uint64_t offset = 0, length = 0;
  std::string name;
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
  /// A Metadata record in the data section (outside chunks), indexed in the summary.
  void add_metadata(const std::string& name, const std::map<std::string, std::string>& metadata);
  /// What has been written so far (message counts and time range; chunk_count counts closed chunks).
  const Statistics& statistics() const;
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
  /// Not a Chunk record but a run of Message records written outside chunks (the spec allows unchunked
  /// files); read as they are, with no CRC. Found only by the scan.
  bool loose_messages = false;
};

struct MessageView {
  const Channel& channel;
  const Schema* schema;  ///< null for schema id 0
  const Message& message;
};

/// Reads an MCAP file with bounded memory: the summary (schemas, channels, chunk and metadata indexes,
/// statistics) when footer and summary are intact (summary CRC checked), else a forward scan of the records
/// that stops at the first incomplete one (a recording cut short) and seeks over chunk bodies. Messages are
/// read one chunk at a time (pread; chunk CRCs checked), so memory is O(largest chunk), not O(file).
/// Const methods may be used from several threads.
class Reader {
 public:
  /// Throws std::runtime_error naming the file if it cannot be opened, is not MCAP (bad magic, first record
  /// not a header) or its header is malformed. A damaged summary is not an error: see warnings().
  explicit Reader(const std::string& path);
  const std::string& profile() const { return profile_; }
  const std::string& library() const { return library_; }
  bool has_summary() const { return has_summary_; }  ///< summary read and used (else: scanned)
  bool truncated() const { return truncated_; }      ///< cut short: no data end, recovered by scanning
  uint64_t file_size() const;
  /// Why the summary was not used, where a cut-short file stops; empty for an intact file.
  const std::vector<std::string>& warnings() const { return warnings_; }
  const std::map<uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<uint16_t, Channel>& channels() const { return channels_; }
  /// In file order.
  const std::vector<ChunkInfo>& chunks() const { return chunks_; }
  /// From the summary, or counted while scanning (then message_count is 0: counting needs every chunk).
  const Statistics& statistics() const { return stats_; }
  const std::vector<MetadataIndex>& metadata_indexes() const { return metadata_indexes_; }
  /// Reads one Metadata record (throws naming file and offset if it is not one).
  Metadata read_metadata(const MetadataIndex& index) const;
  /// The first Metadata record named `name`, if any.
  std::optional<Metadata> metadata(const std::string& name) const;
  /// The messages of one chunk of chunks(), in file order (its CRC checked; throws naming file and offset).
  std::vector<Message> chunk_messages(const ChunkInfo& c) const;
  /// Every message in log-time order (ties in file order), streamed: chunks are decoded as the merge over
  /// their start times needs them, so only chunks that overlap in time are held together. At a corrupt
  /// chunk it throws (file and chunk offset named) after handing out every message that precedes it.
  void for_each(const std::function<void(const MessageView&)>& fn) const;
  /// All messages in log-time order: for_each into memory (O(file); for tests and small files).
  std::vector<Message> read_messages() const;
  const std::string& path() const { return path_; }

 private:
  bool read_summary();
  void scan(bool keep_summary_records);
  std::vector<uint8_t> chunk_records(const ChunkInfo& c) const;

  std::string path_, profile_, library_;
  std::shared_ptr<const detail::File> file_;
  bool has_summary_ = false, truncated_ = false;
  std::vector<std::string> warnings_;
  std::map<uint16_t, Schema> schemas_;
  std::map<uint16_t, Channel> channels_;
  std::vector<ChunkInfo> chunks_;
  std::vector<MetadataIndex> metadata_indexes_;
  Statistics stats_;
};

}  // namespace flexstereo::record
