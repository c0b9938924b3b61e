#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <cstring>

#include "format.hpp"

namespace flexstereo::record {
using namespace detail;

namespace {
std::vector<uint8_t> channel_record(const Channel& c) {
  Out o;
  o.u<uint16_t>(c.id);
  o.u<uint16_t>(c.schema_id);
  o.str(c.topic);
  o.str(c.message_encoding);
  o.map(c.metadata);
  return record(kChannel, o.b);
}
std::vector<uint8_t> schema_record(const Schema& s) {
  Out o;
  o.u<uint16_t>(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.str(s.data);
  return record(kSchema, o.b);
}
}  // namespace

struct Writer::Impl {
  std::string path;
  WriterOptions opt;
  std::FILE* f = nullptr;
  uint64_t offset = 0;   // bytes written so far
  uint32_t data_crc = 0; // running CRC of the data section
  bool closed = false;
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<std::vector<uint8_t>> chunk_indexes;  // ChunkIndex records for the summary
  std::vector<std::vector<uint8_t>> metadata_indexes;  // MetadataIndex records for the summary
  Statistics stats;
  // Open chunk.
  Out chunk;
  uint64_t chunk_start = 0, chunk_end = 0;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_msg_index;  // channel -> (log_time, offset)

  void put(const std::vector<uint8_t>& bytes, bool data_section = true) {
    if (std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size())
      throw std::runtime_error("mcap: " + path + ": write failed: " + std::strerror(errno));
    if (data_section) data_crc = crc32(bytes.data(), bytes.size(), data_crc);
    offset += bytes.size();
  }

  void flush_chunk() {
    if (chunk.b.empty()) return;
    const auto compressed = compress(opt.compression, chunk.b, opt.zstd_level);
    Out c;
    c.u<uint64_t>(chunk_start);
    c.u<uint64_t>(chunk_end);
    c.u<uint64_t>(chunk.b.size());
    c.u<uint32_t>(crc32(chunk.b.data(), chunk.b.size()));
    c.str(to_string(opt.compression));
    c.u<uint64_t>(compressed.size());
    c.raw(compressed.data(), compressed.size());
    const uint64_t chunk_offset = offset;
    put(record(kChunk, c.b));
    const uint64_t chunk_length = offset - chunk_offset;
    // Message indexes follow their chunk; the chunk index points at each.
    Out offsets;
    const uint64_t index_start = offset;
    for (auto& [ch, tuples] : chunk_msg_index) {
      offsets.u<uint16_t>(ch);
      offsets.u<uint64_t>(offset);
      // Sorted by log time so index readers can merge without re-sorting (ties keep write order).
      std::stable_sort(tuples.begin(), tuples.end(), [](auto& a, auto& b) { return a.first < b.first; });
      Out mi;
      mi.u<uint16_t>(ch);
      mi.u<uint32_t>(uint32_t(tuples.size() * 16));
      for (const auto& [t, off] : tuples) { mi.u<uint64_t>(t); mi.u<uint64_t>(off); }
      put(record(kMessageIndex, mi.b));
    }
    Out ci;
    ci.u<uint64_t>(chunk_start);
    ci.u<uint64_t>(chunk_end);
    ci.u<uint64_t>(chunk_offset);
    ci.u<uint64_t>(chunk_length);
    ci.u<uint32_t>(uint32_t(offsets.b.size()));
    ci.raw(offsets.b.data(), offsets.b.size());
    ci.u<uint64_t>(offset - index_start);
    ci.str(to_string(opt.compression));
    ci.u<uint64_t>(compressed.size());
    ci.u<uint64_t>(chunk.b.size());
    chunk_indexes.push_back(record(kChunkIndex, ci.b));
    ++stats.chunk_count;
    chunk.b.clear();
    chunk_msg_index.clear();
    std::fflush(f);
    if (opt.fsync_chunks) ::fsync(fileno(f));
  }
};

Writer::Writer(const std::string& path, WriterOptions options) : impl_(new Impl), path_(path) {
  impl_->path = path;
  impl_->opt = options;
  if (options.chunk_size == 0) throw std::runtime_error("mcap: " + path + ": chunk_size must be > 0");
  impl_->f = std::fopen(path.c_str(), "wb");
  if (!impl_->f) throw std::runtime_error("mcap: cannot create " + path + ": " + std::strerror(errno));
  impl_->put(std::vector<uint8_t>(kMagic, kMagic + 8));
  Out h;
  h.str(options.profile);
  h.str(options.library);
  impl_->put(record(kHeader, h.b));
  std::fflush(impl_->f);  // a reader of the file being written finds its magic and header at once
}

Writer::~Writer() {
  try { close(); } catch (...) {}
}

uint16_t Writer::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  Schema s{uint16_t(impl_->schemas.size() + 1), name, encoding, data};
  impl_->put(schema_record(s));
  impl_->schemas.push_back(s);
  return s.id;
}


uint16_t Writer::add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                             const std::map<std::string, std::string>& metadata) {
  if (schema_id > impl_->schemas.size())
    throw std::runtime_error("mcap: " + path_ + ": channel '" + topic + "' uses unknown schema id " +
                             std::to_string(schema_id));
  Channel c{uint16_t(impl_->channels.size() + 1), schema_id, topic, message_encoding, metadata};
  impl_->put(channel_record(c));
  impl_->channels.push_back(c);
  impl_->stats.channel_message_counts[c.id] = 0;
  return c.id;
}

void Writer::write(uint16_t channel_id, uint64_t log_time, uint64_t publish_time, const uint8_t* data,
                   std::size_t size, uint32_t sequence) {
  auto& d = *impl_;
  if (d.closed) throw std::runtime_error("mcap: " + path_ + ": write after close");
  if (channel_id == 0 || channel_id > d.channels.size())
    throw std::runtime_error("mcap: " + path_ + ": write on unknown channel id " + std::to_string(channel_id));
  if (d.chunk.b.empty()) d.chunk_start = d.chunk_end = log_time;
  d.chunk_start = std::min(d.chunk_start, log_time);
  d.chunk_end = std::max(d.chunk_end, log_time);
  d.chunk_msg_index[channel_id].emplace_back(log_time, d.chunk.b.size());
  d.chunk.u<uint8_t>(kMessage);
  d.chunk.u<uint64_t>(2 + 4 + 8 + 8 + size);
  d.chunk.u<uint16_t>(channel_id);
  d.chunk.u<uint32_t>(sequence);
  d.chunk.u<uint64_t>(log_time);
  d.chunk.u<uint64_t>(publish_time);
  d.chunk.raw(data, size);
  auto& s = d.stats;
  if (s.message_count == 0) s.message_start_time = s.message_end_time = log_time;
  s.message_start_time = std::min(s.message_start_time, log_time);
  s.message_end_time = std::max(s.message_end_time, log_time);
  ++s.message_count;
  ++s.channel_message_counts[channel_id];
  if (d.chunk.b.size() >= d.opt.chunk_size) d.flush_chunk();
}

void Writer::flush_chunk() {
  if (!impl_->closed) impl_->flush_chunk();
}

void Writer::add_metadata(const std::string& name, const std::map<std::string, std::string>& metadata) {
  auto& d = *impl_;
  if (d.closed) throw std::runtime_error("mcap: " + path_ + ": metadata after close");
  // Metadata records belong to the data section, never inside a chunk: written directly (the open chunk,
  // still in memory, follows it).
  Out m;
  m.str(name);
  m.map(metadata);
  const uint64_t offset = d.offset;
  d.put(record(kMetadata, m.b));
  Out ix;
  ix.u<uint64_t>(offset);
  ix.u<uint64_t>(d.offset - offset);
  ix.str(name);
  d.metadata_indexes.push_back(record(kMetadataIndex, ix.b));
  ++d.stats.metadata_count;
}

const Statistics& Writer::statistics() const { return impl_->stats; }

void Writer::close() {
  auto& d = *impl_;
  if (d.closed) return;
  d.closed = true;
  d.flush_chunk();
  Out de;
  de.u<uint32_t>(d.data_crc);
  d.put(record(kDataEnd, de.b), false);
  // Summary: schemas, channels, chunk indexes, statistics, metadata indexes, then one summary offset per group.
  const uint64_t summary_start = d.offset;
  uint32_t summary_crc = 0;
  auto put_summary = [&](const std::vector<uint8_t>& r) {
    d.put(r, false);
    summary_crc = crc32(r.data(), r.size(), summary_crc);
  };
  struct Group { uint8_t op; uint64_t start, length; };
  std::vector<Group> groups;
  auto group = [&](uint8_t op, const std::vector<std::vector<uint8_t>>& recs) {
    if (recs.empty()) return;
    const uint64_t start = d.offset;
    for (const auto& r : recs) put_summary(r);
    groups.push_back({op, start, d.offset - start});
  };
  std::vector<std::vector<uint8_t>> recs;
  for (const auto& s : d.schemas) recs.push_back(schema_record(s));
  group(kSchema, recs);
  recs.clear();
  for (const auto& c : d.channels) recs.push_back(channel_record(c));
  group(kChannel, recs);
  group(kChunkIndex, d.chunk_indexes);
  Out st;
  const auto& s = d.stats;
  st.u<uint64_t>(s.message_count);
  st.u<uint16_t>(uint16_t(d.schemas.size()));
  st.u<uint32_t>(uint32_t(d.channels.size()));
  st.u<uint32_t>(0);  // attachments
  st.u<uint32_t>(s.metadata_count);
  st.u<uint32_t>(s.chunk_count);
  st.u<uint64_t>(s.message_start_time);
  st.u<uint64_t>(s.message_end_time);
  Out counts;
  for (const auto& [ch, n] : s.channel_message_counts) { counts.u<uint16_t>(ch); counts.u<uint64_t>(n); }
  st.u<uint32_t>(uint32_t(counts.b.size()));
  st.raw(counts.b.data(), counts.b.size());
  group(kStatistics, {record(kStatistics, st.b)});
  group(kMetadataIndex, d.metadata_indexes);
  const uint64_t summary_offset_start = d.offset;
  for (const auto& g : groups) {
    Out so;
    so.u<uint8_t>(g.op);
    so.u<uint64_t>(g.start);
    so.u<uint64_t>(g.length);
    put_summary(record(kSummaryOffset, so.b));
  }
  // Footer CRC covers the summary and the footer up to (excluding) its own crc field.
  Out ft;
  ft.u<uint8_t>(kFooter);
  ft.u<uint64_t>(20);
  ft.u<uint64_t>(summary_start);
  ft.u<uint64_t>(summary_offset_start);
  summary_crc = crc32(ft.b.data(), ft.b.size(), summary_crc);
  ft.u<uint32_t>(summary_crc);
  d.put(ft.b, false);
  d.put(std::vector<uint8_t>(kMagic, kMagic + 8), false);
  const bool ok = std::fclose(d.f) == 0;
  d.f = nullptr;
  if (!ok) throw std::runtime_error("mcap: " + path_ + ": close failed: " + std::strerror(errno));
}

}  // namespace flexstereo::record
