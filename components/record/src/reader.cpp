// Streaming MCAP reader: summary and chunk index when intact, else a forward scan of complete records;
// chunks are read with pread one at a time, so memory follows the largest chunk, not the file (docs/record.md).
#include <algorithm>
#include <cstring>
#include <queue>

#include "format.hpp"

namespace flexstereo::record {
using namespace detail;

namespace {
// Records other than chunks and messages are read whole during the scan; beyond this a length field is
// taken as damage, not as a schema or metadata record (real ones are kilobytes).
constexpr uint64_t kMaxSmallRecord = 64ull << 20;
// Message records written outside chunks are grouped into runs of at most this many bytes, each read
// like one uncompressed chunk.
constexpr uint64_t kLooseRunBytes = 4ull << 20;

uint64_t le64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

Schema parse_schema(In in) {
  Schema s;
  s.id = in.u<uint16_t>();
  s.name = in.str();
  s.encoding = in.str();
  s.data = in.str();
  return s;
}
Channel parse_channel(In in) {
  Channel c;
  c.id = in.u<uint16_t>();
  c.schema_id = in.u<uint16_t>();
  c.topic = in.str();
  c.message_encoding = in.str();
  c.metadata = in.map();
  return c;
}
ChunkInfo parse_chunk_index(In in) {
  ChunkInfo c;
  c.message_start_time = in.u<uint64_t>();
  c.message_end_time = in.u<uint64_t>();
  c.offset = in.u<uint64_t>();
  c.length = in.u<uint64_t>();
  const auto map_len = in.u<uint32_t>();
  in.need(map_len);
  in.pos += map_len;
  in.u<uint64_t>();  // message_index_length
  c.compression = in.str();
  in.u<uint64_t>();  // compressed_size
  c.uncompressed_size = in.u<uint64_t>();
  return c;
}
Statistics parse_statistics(In in) {
  Statistics s;
  s.message_count = in.u<uint64_t>();
  s.schema_count = in.u<uint16_t>();
  s.channel_count = in.u<uint32_t>();
  s.attachment_count = in.u<uint32_t>();
  s.metadata_count = in.u<uint32_t>();
  s.chunk_count = in.u<uint32_t>();
  s.message_start_time = in.u<uint64_t>();
  s.message_end_time = in.u<uint64_t>();
  const auto len = in.u<uint32_t>();
  in.need(len);
  In m{in.p + in.pos, len};
  while (m.left() > 0) { auto ch = m.u<uint16_t>(); s.channel_message_counts[ch] = m.u<uint64_t>(); }
  return s;
}
MetadataIndex parse_metadata_index(In in) {
  MetadataIndex m;
  m.offset = in.u<uint64_t>();
  m.length = in.u<uint64_t>();
  m.name = in.str();
  return m;
}
std::string op_name(uint8_t op) { return "opcode 0x" + std::string(1, "0123456789abcdef"[op >> 4]) + "0123456789abcdef"[op & 15]; }
}  // namespace

Reader::Reader(const std::string& path) : path_(path), file_(std::make_shared<File>(path)) {
  const File& f = *file_;
  uint8_t magic[8] = {};
  if (f.size() < 8 || (f.read(0, magic, 8), std::memcmp(magic, kMagic, 8) != 0))
    throw std::runtime_error("mcap: " + path + " is not an MCAP file (bad magic)");
  // The header: the first record after the magic (written before anything else, so even a file cut short
  // has it unless it holds no record at all).
  if (f.size() < 8 + kRecordPrefix) throw std::runtime_error("mcap: " + path + " was cut short before its header record");
  uint8_t prefix[kRecordPrefix];
  f.read(8, prefix, kRecordPrefix);
  const uint64_t len = le64(prefix + 1);
  if (prefix[0] != kHeader) throw std::runtime_error("mcap: " + path + ": first record is not a header");
  if (len > f.size() - 8 - kRecordPrefix) throw std::runtime_error("mcap: " + path + " was cut short inside its header record");
  if (len > kMaxSmallRecord) throw std::runtime_error("mcap: " + path + ": malformed header record (length " + std::to_string(len) + ")");
  const auto header = f.read(8 + kRecordPrefix, std::size_t(len));
  try {
    In h{header.data(), header.size()};
    profile_ = h.str();
    library_ = h.str();
  } catch (const Truncated& e) {
    throw std::runtime_error("mcap: " + path + ": malformed header record (" + e.what() + ")");
  }
  if (!read_summary()) scan(false);
}

uint64_t Reader::file_size() const { return file_->size(); }

bool Reader::read_summary() {
  const File& f = *file_;
  const uint64_t n = f.size();
  if (n < 8 + kRecordPrefix + kFooterRecord + 8) return false;
  const uint64_t footer = n - 8 - kFooterRecord;
  const auto tail = f.read(footer, kFooterRecord + 8);
  if (std::memcmp(tail.data() + kFooterRecord, kMagic, 8) != 0) return false;  // no trailing magic: cut short
  auto give_up = [&](const std::string& why) {
    warnings_.push_back("mcap: " + path_ + ": " + why + ": summary ignored, records scanned instead");
    schemas_.clear();
    channels_.clear();
    chunks_.clear();
    metadata_indexes_.clear();
    stats_ = {};
    return false;
  };
  if (tail[0] != kFooter || le64(tail.data() + 1) != 20) return give_up("malformed footer");
  In ft{tail.data() + kRecordPrefix, 20};
  const auto summary_start = ft.u<uint64_t>();
  ft.u<uint64_t>();  // summary_offset_start: the groups are not needed, the summary is read whole
  const auto crc = ft.u<uint32_t>();
  if (summary_start == 0) return false;  // written without a summary
  if (summary_start < 8 + kRecordPrefix || summary_start > footer) return give_up("footer points outside the file");
  // The summary is the file's index: O(number of chunks), not O(file).
  auto summary = f.read(summary_start, std::size_t(footer - summary_start));
  if (crc != 0) {
    uint32_t actual = crc32(summary.data(), summary.size());
    actual = crc32(tail.data(), kRecordPrefix + 16, actual);  // the footer up to its crc field
    if (actual != crc) return give_up("summary CRC mismatch");
  }
  try {
    std::size_t pos = 0;
    while (pos < summary.size()) {
      In hdr{summary.data() + pos, summary.size() - pos};
      const auto op = hdr.u<uint8_t>();
      const auto len = hdr.u<uint64_t>();
      if (len > summary.size() - pos - kRecordPrefix) return give_up("summary record overruns the footer");
      In in{summary.data() + pos + kRecordPrefix, std::size_t(len)};
      if (op == kSchema) { auto s = parse_schema(in); schemas_[s.id] = s; }
      else if (op == kChannel) { auto c = parse_channel(in); channels_[c.id] = c; }
      else if (op == kChunkIndex) chunks_.push_back(parse_chunk_index(in));
      else if (op == kStatistics) stats_ = parse_statistics(in);
      else if (op == kMetadataIndex) metadata_indexes_.push_back(parse_metadata_index(in));
      pos += kRecordPrefix + std::size_t(len);
    }
  } catch (const Truncated&) {
    return give_up("malformed summary record");
  }
  std::stable_sort(chunks_.begin(), chunks_.end(), [](const ChunkInfo& a, const ChunkInfo& b) { return a.offset < b.offset; });
  has_summary_ = true;
  // Messages but no chunk index: a file written without chunks (or without chunk indexes). The summary's
  // schemas, channels and statistics stand; the scan finds where the messages are.
  if (chunks_.empty() && stats_.message_count > 0) scan(true);
  return true;
}

void Reader::scan(bool keep_summary_records) {
  const File& f = *file_;
  const uint64_t n = f.size();
  Window w(f);
  uint64_t pos = 8;
  bool data_end = false;
  std::string stop;  // why the scan ended before a data end record
  std::size_t run = SIZE_MAX;  // chunks_ index of the open run of loose Message records
  const bool metadata_from_summary = keep_summary_records && !metadata_indexes_.empty();
  for (;;) {
    if (pos + kRecordPrefix > n) {
      if (pos < n) stop = "an incomplete record prefix";
      else stop = "the end of the file";
      break;
    }
    const uint8_t* hdr = w.at(pos, kRecordPrefix);
    const uint8_t op = hdr[0];
    const uint64_t len = le64(hdr + 1);
    if (op == 0) {  // opcode 0 is reserved; zero-filled space after a power loss looks like this
      stop = "zero bytes (no record)";
      break;
    }
    if (len > n - pos - kRecordPrefix) {
      stop = "an incomplete record (" + op_name(op) + ", " + std::to_string(len) + " bytes declared, " +
             std::to_string(n - pos - kRecordPrefix) + " present)";
      break;
    }
    const uint64_t body = pos + kRecordPrefix;
    try {
      if (op == kSchema || op == kChannel || op == kMetadata) {
        if (len > kMaxSmallRecord) throw Truncated("record too large");
        In in{w.at(body, std::size_t(len)), std::size_t(len)};
        if (op == kSchema) { auto s = parse_schema(in); schemas_.emplace(s.id, s); }
        else if (op == kChannel) { auto c = parse_channel(in); channels_.emplace(c.id, c); }
        else if (!metadata_from_summary) metadata_indexes_.push_back({pos, kRecordPrefix + len, in.str()});
      } else if (op == kChunk) {
        // Only the chunk's fixed fields are read here; its body is skipped (read when its messages are).
        const std::size_t k = std::size_t(std::min<uint64_t>(len, 4096));
        In in{w.at(body, k), k};
        ChunkInfo c;
        c.offset = pos;
        c.length = kRecordPrefix + len;
        c.message_start_time = in.u<uint64_t>();
        c.message_end_time = in.u<uint64_t>();
        c.uncompressed_size = in.u<uint64_t>();
        in.u<uint32_t>();
        c.compression = in.str();
        chunks_.push_back(c);
      } else if (op == kMessage) {
        In in{w.at(body, std::size_t(std::min<uint64_t>(len, 22))), std::size_t(std::min<uint64_t>(len, 22))};
        in.u<uint16_t>();
        in.u<uint32_t>();
        const auto t = in.u<uint64_t>();
        const uint64_t size = kRecordPrefix + len;
        if (run != SIZE_MAX && chunks_[run].offset + chunks_[run].length == pos && chunks_[run].length + size <= kLooseRunBytes) {
          ChunkInfo& r = chunks_[run];
          r.length += size;
          r.uncompressed_size = r.length;
          r.message_start_time = std::min(r.message_start_time, t);
          r.message_end_time = std::max(r.message_end_time, t);
        } else {
          ChunkInfo r;
          r.offset = pos;
          r.length = r.uncompressed_size = size;
          r.message_start_time = r.message_end_time = t;
          r.loose_messages = true;
          chunks_.push_back(r);
          run = chunks_.size() - 1;
        }
      } else if (op == kDataEnd) {
        // Its data_section_crc is not checked: that would read every byte a second time, and each chunk's
        // own CRC is checked when its messages are read.
        data_end = true;
        break;
      } else if (op == kFooter) {
        stop = "a footer without a data end record";
        break;
      }
      // Header (already read), MessageIndex, Attachment and index records: skipped.
    } catch (const Truncated&) {
      stop = "a malformed record (" + op_name(op) + ") at offset " + std::to_string(pos);
      break;
    }
    pos = body + len;
  }
  truncated_ = !data_end;
  std::size_t real_chunks = 0;
  for (const auto& c : chunks_) real_chunks += !c.loose_messages;
  if (truncated_) {
    warnings_.push_back("mcap: " + path_ + " was cut short (no data end, summary or footer): read " +
                        std::to_string(real_chunks) + " complete chunks up to byte " + std::to_string(pos) + " of " +
                        std::to_string(n) + ", stopped at " + stop);
  } else if (!keep_summary_records && warnings_.empty()) {
    warnings_.push_back("mcap: " + path_ + " has no summary (data section complete): records scanned");
  }
  if (keep_summary_records) return;
  stats_.schema_count = uint16_t(schemas_.size());
  stats_.channel_count = uint32_t(channels_.size());
  stats_.chunk_count = uint32_t(real_chunks);
  stats_.metadata_count = uint32_t(metadata_indexes_.size());
  for (std::size_t i = 0; i < chunks_.size(); ++i) {
    stats_.message_start_time = i == 0 ? chunks_[i].message_start_time : std::min(stats_.message_start_time, chunks_[i].message_start_time);
    stats_.message_end_time = std::max(stats_.message_end_time, chunks_[i].message_end_time);
  }
}

std::vector<uint8_t> Reader::chunk_records(const ChunkInfo& c) const {
  const File& f = *file_;
  const std::string where = "mcap: " + path_ + ": chunk at offset " + std::to_string(c.offset) + ": ";
  if (c.offset > f.size() || c.length > f.size() - c.offset || c.length < kRecordPrefix)
    throw std::runtime_error(where + "lies outside the file");
  if (c.loose_messages) return f.read(c.offset, std::size_t(c.length));
  // The record is read into this thread's buffer, kept for the next chunk (it only grows, to the largest
  // chunk): no allocation and page faults per chunk for bytes that are decompressed and dropped.
  thread_local std::vector<uint8_t> buf;
  if (buf.size() < c.length) buf.resize(std::size_t(c.length));
  f.read(c.offset, buf.data(), std::size_t(c.length));
  if (buf[0] != kChunk || le64(buf.data() + 1) > c.length - kRecordPrefix)
    throw std::runtime_error(where + "no chunk record there");
  In in{buf.data() + kRecordPrefix, std::size_t(le64(buf.data() + 1))};
  try {
    in.u<uint64_t>();
    in.u<uint64_t>();
    const auto size = in.u<uint64_t>();
    const auto crc = in.u<uint32_t>();
    const auto compression = in.str();
    const auto n = in.u<uint64_t>();
    in.need(n);
    std::vector<uint8_t> out;
    if (compression.empty()) {
      if (n != size) throw std::runtime_error(where + "uncompressed chunk size mismatch");
      out.assign(in.p + in.pos, in.p + in.pos + n);
    } else {
      try {
        out = decompress(compression, in.p + in.pos, std::size_t(n), size);
      } catch (const std::runtime_error& e) {
        throw std::runtime_error(where + e.what());
      }
    }
    if (crc != 0 && crc32(out.data(), out.size()) != crc)
      throw std::runtime_error(where + "CRC mismatch (corrupted data)");
    return out;
  } catch (const Truncated&) {
    throw std::runtime_error(where + "malformed chunk record");
  }
}

std::vector<Message> Reader::chunk_messages(const ChunkInfo& c) const {
  std::vector<Message> out;
  const auto recs = chunk_records(c);
  const std::string where = "mcap: " + path_ + ": chunk at offset " + std::to_string(c.offset) + ": ";
  std::size_t pos = 0;
  try {
    while (pos < recs.size()) {
      In hdr{recs.data() + pos, recs.size() - pos};
      const auto op = hdr.u<uint8_t>();
      const auto len = hdr.u<uint64_t>();
      if (len > recs.size() - pos - kRecordPrefix) throw std::runtime_error(where + "record overruns the chunk");
      if (op == kMessage) {
        In in{recs.data() + pos + kRecordPrefix, std::size_t(len)};
        Message m;
        m.channel_id = in.u<uint16_t>();
        m.sequence = in.u<uint32_t>();
        m.log_time = in.u<uint64_t>();
        m.publish_time = in.u<uint64_t>();
        m.data.assign(in.p + in.pos, in.p + in.n);
        out.push_back(std::move(m));
      }
      // Schema/Channel records inside chunks are allowed by the spec; the writer never puts them there.
      pos += kRecordPrefix + std::size_t(len);
    }
  } catch (const Truncated&) {
    throw std::runtime_error(where + "malformed record at chunk byte " + std::to_string(pos));
  }
  return out;
}

void Reader::for_each(const std::function<void(const MessageView&)>& fn) const {
  // Merge over chunks by start time: a chunk is decoded once no pending message can precede its first.
  std::vector<const ChunkInfo*> order;
  order.reserve(chunks_.size());
  for (const auto& c : chunks_) order.push_back(&c);
  std::stable_sort(order.begin(), order.end(), [](const ChunkInfo* a, const ChunkInfo* b) {
    return a->message_start_time < b->message_start_time;
  });
  struct Pending {
    Message m;
    uint64_t chunk_offset;
    std::size_t index;
  };
  struct Later {
    bool operator()(const Pending& a, const Pending& b) const {
      if (a.m.log_time != b.m.log_time) return a.m.log_time > b.m.log_time;
      if (a.chunk_offset != b.chunk_offset) return a.chunk_offset > b.chunk_offset;
      return a.index > b.index;
    }
  };
  std::priority_queue<Pending, std::vector<Pending>, Later> heap;
  std::size_t next = 0;
  std::string error;
  for (;;) {
    while (error.empty() && next < order.size() &&
           (heap.empty() || order[next]->message_start_time <= heap.top().m.log_time)) {
      const ChunkInfo& c = *order[next++];
      try {
        auto msgs = chunk_messages(c);
        for (std::size_t i = 0; i < msgs.size(); ++i) heap.push(Pending{std::move(msgs[i]), c.offset, i});
      } catch (const std::runtime_error& e) {
        error = e.what();  // thrown once the messages before this chunk are out
      }
    }
    if (heap.empty()) break;
    Pending p = std::move(const_cast<Pending&>(heap.top()));  // keys are integers: the heap stays ordered
    heap.pop();
    const auto ch = channels_.find(p.m.channel_id);
    if (ch == channels_.end())
      throw std::runtime_error("mcap: " + path_ + ": chunk at offset " + std::to_string(p.chunk_offset) +
                               ": message on unknown channel " + std::to_string(p.m.channel_id));
    const auto s = schemas_.find(ch->second.schema_id);
    fn(MessageView{ch->second, s == schemas_.end() ? nullptr : &s->second, p.m});
  }
  if (!error.empty()) throw std::runtime_error(error);
}

std::vector<Message> Reader::read_messages() const {
  std::vector<Message> out;
  for_each([&](const MessageView& v) { out.push_back(v.message); });
  return out;
}

Metadata Reader::read_metadata(const MetadataIndex& index) const {
  const File& f = *file_;
  const std::string where = "mcap: " + path_ + ": metadata record at offset " + std::to_string(index.offset) + ": ";
  if (index.offset > f.size() || index.length > f.size() - index.offset || index.length < kRecordPrefix ||
      index.length > kMaxSmallRecord)
    throw std::runtime_error(where + "lies outside the file");
  const auto rec = f.read(index.offset, std::size_t(index.length));
  if (rec[0] != kMetadata || le64(rec.data() + 1) != index.length - kRecordPrefix)
    throw std::runtime_error(where + "no metadata record there");
  try {
    In in{rec.data() + kRecordPrefix, rec.size() - kRecordPrefix};
    Metadata m;
    m.name = in.str();
    m.metadata = in.map();
    return m;
  } catch (const Truncated&) {
    throw std::runtime_error(where + "malformed metadata record");
  }
}

std::optional<Metadata> Reader::metadata(const std::string& name) const {
  for (const auto& i : metadata_indexes_)
    if (i.name == name) return read_metadata(i);
  return std::nullopt;
}

}  // namespace flexstereo::record
