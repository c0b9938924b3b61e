#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "format.hpp"

namespace flexstereo::record {
using namespace detail;

namespace {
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
}  // namespace

Reader::Reader(const std::string& path) : path_(path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("mcap: cannot open " + path + ": " + std::strerror(errno));
  file_.assign(std::istreambuf_iterator<char>(f), {});
  if (file_.size() < 8 || std::memcmp(file_.data(), kMagic, 8) != 0)
    throw std::runtime_error("mcap: " + path + " is not an MCAP file (bad magic)");
  try {
    if (!read_summary()) scan();
  } catch (const Truncated& e) {
    throw std::runtime_error("mcap: " + path + ": malformed header or summary record (" + e.what() + ")");
  }
}

bool Reader::read_summary() {
  const std::size_t n = file_.size();
  if (n < 8 + kFooterRecord + 8 || std::memcmp(file_.data() + n - 8, kMagic, 8) != 0) return false;
  const std::size_t footer = n - 8 - kFooterRecord;
  if (file_[footer] != kFooter) return false;
  In ft{file_.data() + footer + kRecordPrefix, 20};
  const auto summary_start = ft.u<uint64_t>();
  ft.u<uint64_t>();
  const auto crc = ft.u<uint32_t>();
  if (summary_start == 0 || summary_start > footer) return false;
  if (crc != 0) {
    const uint32_t actual = crc32(file_.data() + summary_start, footer + kRecordPrefix + 16 - summary_start);
    if (actual != crc) throw std::runtime_error("mcap: " + path_ + ": summary CRC mismatch");
  }
  std::size_t pos = summary_start;
  while (pos < footer) {
    In hdr{file_.data() + pos, footer - pos};
    const auto op = hdr.u<uint8_t>();
    const auto len = hdr.u<uint64_t>();
    if (len > footer - pos - kRecordPrefix) throw std::runtime_error("mcap: " + path_ + ": summary record overruns footer");
    In in{file_.data() + pos + kRecordPrefix, std::size_t(len)};
    if (op == kSchema) { auto s = parse_schema(in); schemas_[s.id] = s; }
    else if (op == kChannel) { auto c = parse_channel(in); channels_[c.id] = c; }
    else if (op == kChunkIndex) chunks_.push_back(parse_chunk_index(in));
    else if (op == kStatistics) stats_ = parse_statistics(in);
    pos += kRecordPrefix + len;
  }
  if (chunks_.empty() && stats_.message_count > 0) {  // summary without chunk indexes: find them by scanning
    schemas_.clear();
    channels_.clear();
    scan();
    truncated_ = false;
    has_summary_ = true;
    return true;
  }
  // Header profile (the first record after the magic).
  In h{file_.data() + 8 + kRecordPrefix, file_.size() - 8 - kRecordPrefix};
  profile_ = h.str();
  has_summary_ = true;
  return true;
}

void Reader::scan() {
  truncated_ = true;
  std::size_t pos = 8;
  uint32_t data_crc = crc32(file_.data(), 8);
  bool first = true;
  while (pos + kRecordPrefix <= file_.size()) {
    In hdr{file_.data() + pos, kRecordPrefix};
    const auto op = hdr.u<uint8_t>();
    const auto len = hdr.u<uint64_t>();
    if (len > file_.size() - pos - kRecordPrefix) break;  // cut short inside this record
    In in{file_.data() + pos + kRecordPrefix, std::size_t(len)};
    try {
      if (first && op != kHeader) throw std::runtime_error("mcap: " + path_ + ": first record is not a header");
      if (op == kHeader) profile_ = in.str();
      else if (op == kSchema) { auto s = parse_schema(in); schemas_[s.id] = s; }
      else if (op == kChannel) { auto c = parse_channel(in); channels_[c.id] = c; }
      else if (op == kChunk) {
        ChunkInfo c;
        c.offset = pos;
        c.length = kRecordPrefix + len;
        c.message_start_time = in.u<uint64_t>();
        c.message_end_time = in.u<uint64_t>();
        c.uncompressed_size = in.u<uint64_t>();
        in.u<uint32_t>();
        c.compression = in.str();
        chunks_.push_back(c);
      } else if (op == kDataEnd) {
        const auto crc = in.u<uint32_t>();
        if (crc != 0 && crc != data_crc)
          throw std::runtime_error("mcap: " + path_ + ": data section CRC mismatch");
        truncated_ = false;  // complete data section, only the summary/footer is missing or damaged
        break;
      }
    } catch (const Truncated&) {
      throw std::runtime_error("mcap: " + path_ + ": malformed record (opcode " + std::to_string(op) +
                               ") at offset " + std::to_string(pos));
    }
    first = false;
    data_crc = crc32(file_.data() + pos, kRecordPrefix + len, data_crc);
    pos += kRecordPrefix + len;
  }
  stats_.schema_count = uint16_t(schemas_.size());
  stats_.channel_count = uint32_t(channels_.size());
  stats_.chunk_count = uint32_t(chunks_.size());
}

std::vector<uint8_t> Reader::chunk_records(const ChunkInfo& c) const {
  const std::string where = "mcap: " + path_ + ": chunk at offset " + std::to_string(c.offset) + ": ";
  if (c.offset + c.length > file_.size() || c.length < kRecordPrefix || file_[c.offset] != kChunk)
    throw std::runtime_error(where + "no chunk record there");
  In in{file_.data() + c.offset + kRecordPrefix, std::size_t(c.length - kRecordPrefix)};
  try {
    in.u<uint64_t>();
    in.u<uint64_t>();
    const auto size = in.u<uint64_t>();
    const auto crc = in.u<uint32_t>();
    const auto compression = in.str();
    const auto n = in.u<uint64_t>();
    in.need(n);
    std::vector<uint8_t> out;
    try {
      out = decompress(compression, in.p + in.pos, n, size);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(where + e.what());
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
      pos += kRecordPrefix + len;
    }
  } catch (const Truncated&) {
    throw std::runtime_error(where + "malformed record at chunk byte " + std::to_string(pos));
  }
  return out;
}

std::vector<Message> Reader::read_messages() const {
  std::vector<Message> out;
  for (const auto& c : chunks_) {
    auto msgs = chunk_messages(c);
    out.insert(out.end(), std::make_move_iterator(msgs.begin()), std::make_move_iterator(msgs.end()));
  }
  std::stable_sort(out.begin(), out.end(), [](const Message& a, const Message& b) { return a.log_time < b.log_time; });
  return out;
}

void Reader::for_each(const std::function<void(const MessageView&)>& fn) const {
  for (const auto& m : read_messages()) {
    const auto ch = channels_.find(m.channel_id);
    if (ch == channels_.end())
      throw std::runtime_error("mcap: " + path_ + ": message on unknown channel " + std::to_string(m.channel_id));
    const auto s = schemas_.find(ch->second.schema_id);
    fn(MessageView{ch->second, s == schemas_.end() ? nullptr : &s->second, m});
  }
}

}  // namespace flexstereo::record
