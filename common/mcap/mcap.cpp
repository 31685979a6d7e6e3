#include "mcap/mcap.hpp"

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace mri::mcap {
namespace {

constexpr char kMagic[] = "\x89MCAP0\r\n";
constexpr std::size_t kMagicSize = 8;

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian fields, strings and maps as the spec lays them out.
struct Out {
  std::string b;
  void u8(std::uint8_t v) { b.push_back(static_cast<char>(v)); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  void str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    b += s;
  }
  void map(const std::map<std::string, std::string>& m) {
    Out e;
    for (const auto& [k, v] : m) e.str(k), e.str(v);
    u32(static_cast<std::uint32_t>(e.b.size()));
    b += e.b;
  }
};

std::string record(std::uint8_t op, const std::string& body) {
  Out o;
  o.u8(op);
  o.u64(body.size());
  o.b += body;
  return o.b;
}

struct In {
  const std::string& b;
  std::size_t at = 0;
  bool ok = true;
  explicit In(const std::string& s) : b(s) {}
  bool need(std::size_t n) {
    if (!ok || b.size() - at < n) ok = false;
    return ok;
  }
  std::uint64_t le(int n) {
    if (!need(static_cast<std::size_t>(n))) return 0;
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(b[at + i])) << (8 * i);
    at += static_cast<std::size_t>(n);
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string bytes(std::size_t n) {
    if (!need(n)) return {};
    std::string s = b.substr(at, n);
    at += n;
    return s;
  }
  std::string str() { return bytes(u32()); }
  std::map<std::string, std::string> map() {
    std::map<std::string, std::string> m;
    const std::size_t len = u32();
    if (!need(len)) return m;
    const std::size_t end = at + len;
    while (ok && at < end) {
      std::string k = str();
      std::string v = str();
      m[std::move(k)] = std::move(v);
    }
    if (at != end) ok = false;
    return m;
  }
  std::string rest() { return bytes(b.size() - at); }
};

std::uint32_t crc(std::uint32_t c, const std::string& s) {
  return static_cast<std::uint32_t>(crc32(c, reinterpret_cast<const Bytef*>(s.data()), static_cast<uInt>(s.size())));
}

std::string compress(Compression c, const std::string& in) {
  if (c == Compression::none) return in;
  std::string out;
  if (c == Compression::zstd) {
    out.resize(ZSTD_compressBound(in.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 3);
    if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
    out.resize(n);
    return out;
  }
  out.resize(LZ4F_compressFrameBound(in.size(), nullptr));
  const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), nullptr);
  if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
  out.resize(n);
  return out;
}

// Nothing when the data does not decompress to exactly `size` bytes.
std::optional<std::string> decompress(const std::string& compression, const std::string& in, std::uint64_t size) {
  if (compression.empty()) return in.size() == size ? std::optional<std::string>(in) : std::nullopt;
  if (size > (std::uint64_t{1} << 32)) return std::nullopt;  // a chunk beyond 4 GiB is no chunk of ours or anyone's
  std::string out(size, '\0');
  if (compression == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n) || n != size) return std::nullopt;
    return out;
  }
  if (compression == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) return std::nullopt;
    std::size_t done = 0, read = 0;
    bool ok = true;
    while (read < in.size()) {
      std::size_t dst = out.size() - done, src = in.size() - read;
      const std::size_t r = LZ4F_decompress(ctx, out.data() + done, &dst, in.data() + read, &src, nullptr);
      if (LZ4F_isError(r) || (dst == 0 && src == 0)) {
        ok = false;
        break;
      }
      done += dst;
      read += src;
      if (r == 0) break;
    }
    LZ4F_freeDecompressionContext(ctx);
    if (!ok || done != size) return std::nullopt;
    return out;
  }
  return std::nullopt;
}

std::string schema_body(const Schema& s) {
  Out o;
  o.u16(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.str(s.data);
  return o.b;
}
std::string channel_body(const Channel& c) {
  Out o;
  o.u16(c.id);
  o.u16(c.schema_id);
  o.str(c.topic);
  o.str(c.message_encoding);
  o.map(c.metadata);
  return o.b;
}

}  // namespace

const char* to_string(Compression c) {
  switch (c) {
    case Compression::none:
      return "";
    case Compression::zstd:
      return "zstd";
    case Compression::lz4:
      return "lz4";
  }
  return "";
}

Compression parse_compression(const std::string& name) {
  if (name.empty() || name == "none") return Compression::none;
  if (name == "zstd") return Compression::zstd;
  if (name == "lz4") return Compression::lz4;
  throw std::invalid_argument("compression '" + name + "': none, zstd or lz4");
}

// ------------------------------------------------------------------------------------ writer

struct ChunkIndex {
  std::uint64_t start = 0, end = 0, offset = 0, length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

struct Writer::Impl {
  std::string records;  // the open chunk's records, uncompressed
  std::uint64_t start = 0, end = 0;
  bool has_message = false;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> index;  // channel -> (log time, offset)
  std::vector<ChunkIndex> chunks;
  struct MetaIndex {
    std::uint64_t offset, length;
    std::string name;
  };
  std::vector<MetaIndex> metadata;
};

Writer::Writer(const std::string& path, const WriterOptions& options) : options_(options), path_(path), impl_(std::make_unique<Impl>()) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  emit(std::string(kMagic, kMagicSize));
  Out h;
  h.str(options_.profile);
  h.str(options_.library);
  emit(record(kHeader, h.b));
  std::fflush(file_);
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
  }
}

void Writer::emit(const std::string& bytes) {
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
  data_crc_ = crc(data_crc_, bytes);
  offset_ += bytes.size();
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  schemas_.push_back(s);
  impl_->records += record(kSchema, schema_body(s));
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return s.id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  Channel c{static_cast<std::uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata};
  channels_.push_back(c);
  impl_->records += record(kChannel, channel_body(c));
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return c.id;
}

void Writer::write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns, const std::uint8_t* data,
                   std::size_t size) {
  if (closed_) throw std::logic_error("mcap: write after close");
  if (channel_id >= channels_.size()) throw std::invalid_argument("mcap: no channel " + std::to_string(channel_id));
  Impl& c = *impl_;
  if (c.has_message && (c.records.size() >= options_.chunk_size_bytes ||
                        (log_time_ns > c.start && log_time_ns - c.start >= options_.chunk_duration_ns)))
    finish_chunk();
  Out m;
  m.u16(channel_id);
  m.u32(++sequence_[channel_id]);
  m.u64(log_time_ns);
  m.u64(publish_time_ns);
  m.b.append(reinterpret_cast<const char*>(data), size);
  c.index[channel_id].emplace_back(log_time_ns, c.records.size());
  c.records += record(kMessage, m.b);
  if (!c.has_message) c.start = c.end = log_time_ns;
  c.start = std::min(c.start, log_time_ns);
  c.end = std::max(c.end, log_time_ns);
  c.has_message = true;
  if (stats_.message_count == 0) stats_.message_start_time = stats_.message_end_time = log_time_ns;
  stats_.message_start_time = std::min(stats_.message_start_time, log_time_ns);
  stats_.message_end_time = std::max(stats_.message_end_time, log_time_ns);
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
}

void Writer::finish_chunk() {
  Impl& c = *impl_;
  if (c.records.empty()) return;
  const std::string compressed = compress(options_.compression, c.records);
  ChunkIndex ci;
  ci.start = c.has_message ? c.start : 0;
  ci.end = c.has_message ? c.end : 0;
  ci.offset = offset_;
  ci.compression = to_string(options_.compression);
  ci.compressed_size = compressed.size();
  ci.uncompressed_size = c.records.size();
  Out body;
  body.u64(ci.start);
  body.u64(ci.end);
  body.u64(ci.uncompressed_size);
  body.u32(crc(0, c.records));
  body.str(ci.compression);
  body.u64(compressed.size());
  body.b += compressed;
  const std::string chunk = record(kChunk, body.b);
  emit(chunk);
  ci.length = chunk.size();
  const std::uint64_t index_start = offset_;
  for (const auto& [channel, entries] : c.index) {
    Out mi;
    mi.u16(channel);
    mi.u32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) mi.u64(t), mi.u64(off);
    ci.message_index_offsets[channel] = offset_;
    emit(record(kMessageIndex, mi.b));
  }
  ci.message_index_length = offset_ - index_start;
  c.chunks.push_back(std::move(ci));
  ++stats_.chunk_count;
  c.records.clear();
  c.index.clear();
  c.has_message = false;
  std::fflush(file_);
}

void Writer::flush() {
  finish_chunk();
  std::fflush(file_);
}

void Writer::write_metadata(const std::string& name, const std::map<std::string, std::string>& values) {
  finish_chunk();  // metadata lies between chunks
  Out o;
  o.str(name);
  o.map(values);
  const std::string r = record(kMetadata, o.b);
  impl_->metadata.push_back({offset_, r.size(), name});
  emit(r);
  ++stats_.metadata_count;
  std::fflush(file_);
}

void Writer::close() {
  if (closed_ || !file_) return;
  closed_ = true;
  finish_chunk();
  Out de;
  de.u32(data_crc_);
  emit(record(kDataEnd, de.b));
  // The summary: every group in one place, then where each group starts.
  const std::uint64_t summary_start = offset_;
  std::uint32_t summary_crc = 0;
  auto put = [&](const std::string& r) {
    emit(r);
    summary_crc = crc(summary_crc, r);
  };
  struct Group {
    std::uint8_t op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t op, const std::vector<std::string>& records) {
    if (records.empty()) return;
    const std::uint64_t start = offset_;
    for (const auto& r : records) put(r);
    groups.push_back({op, start, offset_ - start});
  };
  std::vector<std::string> rs;
  for (const Schema& s : schemas_) rs.push_back(record(kSchema, schema_body(s)));
  group(kSchema, rs);
  rs.clear();
  for (const Channel& c : channels_) rs.push_back(record(kChannel, channel_body(c)));
  group(kChannel, rs);
  {
    Out s;
    s.u64(stats_.message_count);
    s.u16(stats_.schema_count);
    s.u32(stats_.channel_count);
    s.u32(stats_.attachment_count);
    s.u32(stats_.metadata_count);
    s.u32(stats_.chunk_count);
    s.u64(stats_.message_start_time);
    s.u64(stats_.message_end_time);
    Out counts;
    for (const auto& [ch, n] : stats_.channel_message_counts) counts.u16(ch), counts.u64(n);
    s.u32(static_cast<std::uint32_t>(counts.b.size()));
    s.b += counts.b;
    group(kStatistics, {record(kStatistics, s.b)});
  }
  rs.clear();
  for (const ChunkIndex& ci : impl_->chunks) {
    Out o;
    o.u64(ci.start);
    o.u64(ci.end);
    o.u64(ci.offset);
    o.u64(ci.length);
    Out offs;
    for (const auto& [ch, off] : ci.message_index_offsets) offs.u16(ch), offs.u64(off);
    o.u32(static_cast<std::uint32_t>(offs.b.size()));
    o.b += offs.b;
    o.u64(ci.message_index_length);
    o.str(ci.compression);
    o.u64(ci.compressed_size);
    o.u64(ci.uncompressed_size);
    rs.push_back(record(kChunkIndex, o.b));
  }
  group(kChunkIndex, rs);
  rs.clear();
  for (const auto& m : impl_->metadata) {
    Out o;
    o.u64(m.offset);
    o.u64(m.length);
    o.str(m.name);
    rs.push_back(record(kMetadataIndex, o.b));
  }
  group(kMetadataIndex, rs);
  const std::uint64_t summary_offset_start = offset_;
  for (const Group& g : groups) {
    Out o;
    o.u8(g.op);
    o.u64(g.start);
    o.u64(g.length);
    put(record(kSummaryOffset, o.b));
  }
  Out f;
  f.u8(kFooter);
  f.u64(20);
  f.u64(summary_start);
  f.u64(summary_offset_start);
  summary_crc = crc(summary_crc, f.b);
  f.u32(summary_crc);
  emit(f.b);
  emit(std::string(kMagic, kMagicSize));
  std::fflush(file_);
  std::fclose(file_);
  file_ = nullptr;
}

// ------------------------------------------------------------------------------------ reader

Reader::Reader(const std::string& path) {
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) throw std::runtime_error("cannot read " + path + ": " + std::strerror(errno));
  char magic[kMagicSize];
  if (std::fread(magic, 1, kMagicSize, file_) != kMagicSize || std::memcmp(magic, kMagic, kMagicSize) != 0) {
    std::fclose(file_);
    file_ = nullptr;
    throw std::runtime_error(path + " is not an MCAP file (no magic)");
  }
}

Reader::~Reader() {
  if (file_) std::fclose(file_);
}

bool Reader::read_record(std::uint8_t& op, std::string& body) {
  unsigned char head[9];
  const std::size_t n = std::fread(head, 1, 9, file_);
  if (n == 0) {
    truncated_ = !footer_;
    return false;
  }
  if (n < 9) {
    truncated_ = true;
    return false;
  }
  op = head[0];
  std::uint64_t len = 0;
  for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(head[1 + i]) << (8 * i);
  if (len > (std::uint64_t{1} << 34)) {  // no record of a sane file is that long: the rest is garbage
    truncated_ = true;
    return false;
  }
  body.resize(len);
  if (len > 0 && std::fread(body.data(), 1, len, file_) != len) {
    truncated_ = true;
    return false;
  }
  return true;
}

void Reader::on_record(std::uint8_t op, const std::string& body, bool in_chunk) {
  In in(body);
  switch (op) {
    case kHeader:
      profile_ = in.str();
      return;
    case kSchema: {
      Schema s;
      s.id = in.u16();
      s.name = in.str();
      s.encoding = in.str();
      s.data = in.str();
      if (in.ok && s.id != 0) schemas_[s.id] = std::move(s);
      return;
    }
    case kChannel: {
      Channel c;
      c.id = in.u16();
      c.schema_id = in.u16();
      c.topic = in.str();
      c.message_encoding = in.str();
      c.metadata = in.map();
      if (in.ok) channels_[c.id] = std::move(c);
      return;
    }
    case kMessage: {
      if (in_summary_) return;
      Message m;
      m.channel_id = in.u16();
      m.sequence = in.u32();
      m.log_time_ns = in.u64();
      m.publish_time_ns = in.u64();
      const std::string data = in.rest();
      if (!in.ok) return;
      m.data.assign(data.begin(), data.end());
      pending_.push_back(std::move(m));
      return;
    }
    case kChunk: {
      if (in_chunk) return;
      in.u64();
      in.u64();
      const std::uint64_t size = in.u64();
      const std::uint32_t want_crc = in.u32();
      const std::string compression = in.str();
      const std::uint64_t n = in.u64();
      if (!in.ok || n > body.size() - in.at) {
        ++bad_chunks_;
        return;
      }
      const std::optional<std::string> records = decompress(compression, body.substr(in.at, n), size);
      if (!records || (want_crc != 0 && crc(0, *records) != want_crc)) {
        ++bad_chunks_;
        return;
      }
      In r(*records);
      while (r.ok && r.at < records->size()) {
        const std::uint8_t inner = r.u8();
        const std::uint64_t len = r.u64();
        if (!r.ok || len > records->size() - r.at) break;
        on_record(inner, r.bytes(len), true);
      }
      return;
    }
    case kMetadata: {
      Metadata m;
      m.name = in.str();
      m.values = in.map();
      if (in.ok) metadata_.push_back(std::move(m));
      return;
    }
    case kStatistics: {
      Statistics s;
      s.message_count = in.u64();
      s.schema_count = in.u16();
      s.channel_count = in.u32();
      s.attachment_count = in.u32();
      s.metadata_count = in.u32();
      s.chunk_count = in.u32();
      s.message_start_time = in.u64();
      s.message_end_time = in.u64();
      const std::uint32_t len = in.u32();
      const std::size_t end = in.at + len;
      while (in.ok && in.at < end) {
        const std::uint16_t ch = in.u16();
        s.channel_message_counts[ch] = in.u64();
      }
      if (in.ok) summary_stats_ = s;
      return;
    }
    case kDataEnd:
      in_summary_ = true;
      return;
    case kFooter:
      footer_ = true;
      return;
    default:
      return;  // indexes, attachments, summary offsets: not needed to read in order
  }
}

bool Reader::next(Message& out) {
  while (pending_at_ >= pending_.size()) {
    pending_.clear();
    pending_at_ = 0;
    if (done_) return false;
    std::uint8_t op = 0;
    std::string body;
    if (!read_record(op, body)) {
      done_ = true;
      return false;
    }
    on_record(op, body, false);
    if (op == kFooter) done_ = true;
  }
  out = std::move(pending_[pending_at_++]);
  return true;
}

std::uint64_t recover(const std::string& in_path, const std::string& out_path, const WriterOptions& options) {
  Reader in(in_path);
  Writer out(out_path, options);
  std::map<std::uint16_t, std::uint16_t> schema_ids, channel_ids;
  std::size_t metadata_done = 0;
  Message m;
  std::uint64_t n = 0;
  auto sync = [&] {
    for (const auto& [id, s] : in.schemas())
      if (!schema_ids.count(id)) schema_ids[id] = out.add_schema(s.name, s.encoding, s.data);
    for (const auto& [id, c] : in.channels())
      if (!channel_ids.count(id))
        channel_ids[id] = out.add_channel(c.schema_id == 0 ? 0 : schema_ids.at(c.schema_id), c.topic, c.message_encoding, c.metadata);
    for (; metadata_done < in.metadata().size(); ++metadata_done) out.write_metadata(in.metadata()[metadata_done].name, in.metadata()[metadata_done].values);
  };
  while (in.next(m)) {
    sync();
    auto ch = channel_ids.find(m.channel_id);
    if (ch == channel_ids.end()) continue;  // a message of a channel the file never declared
    out.write(ch->second, m.log_time_ns, m.publish_time_ns, m.data.data(), m.data.size());
    ++n;
  }
  sync();
  out.close();
  return n;
}

}  // namespace mri::mcap
