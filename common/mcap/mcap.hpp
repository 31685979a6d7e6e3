// MCAP files (https://mcap.dev/spec, version 0): a chunked, indexed container of timestamped
// messages. The writer streams: a chunk is written out when it holds chunk_size_bytes or spans
// chunk_duration_ns, so memory stays bounded and a killed writer leaves every finished chunk
// readable; close() adds the data end, the summary (schemas, channels, statistics, chunk and metadata
// indexes, summary offsets) and the footer. The reader reads a file from its start, chunk by chunk,
// and stops cleanly at a truncated tail. recover() turns a file whose writer was killed into a
// complete one. No DDS here: the bytes of a message are whatever the caller gives.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mri::mcap {

enum class Compression { none, zstd, lz4 };
// "", "zstd" or "lz4", as MCAP names them; parse_compression() throws std::invalid_argument otherwise.
const char* to_string(Compression c);
Compression parse_compression(const std::string& name);

struct Schema {
  std::uint16_t id = 0;
  std::string name;      // ros2: pkg/msg/Type
  std::string encoding;  // ros2msg
  std::string data;      // the definition text
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  // cdr
  std::map<std::string, std::string> metadata;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::vector<std::uint8_t> data;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> values;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct WriterOptions {
  std::string profile = "ros2";
  std::string library = "mri";
  Compression compression = Compression::zstd;
  std::size_t chunk_size_bytes = 1 << 20;           // uncompressed records a chunk holds at most
  std::uint64_t chunk_duration_ns = 1'000'000'000;  // log time a chunk spans at most
};

class Writer {
 public:
  // Creates (or truncates) path. Throws std::runtime_error when it cannot.
  Writer(const std::string& path, const WriterOptions& options = {});
  ~Writer();  // closes
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  // One message; its sequence number counts per channel from 1.
  void write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns, const std::uint8_t* data,
             std::size_t size);
  void write_metadata(const std::string& name, const std::map<std::string, std::string>& values);
  // Writes out the open chunk now (so far, everything is on disk once this returns).
  void flush();
  // The summary and the footer; nothing may be written after it.
  void close();

  const Statistics& statistics() const { return stats_; }
  std::uint64_t bytes_written() const { return offset_; }

 private:
  struct Impl;
  void emit(const std::string& bytes);
  void finish_chunk();
  WriterOptions options_;
  std::FILE* file_ = nullptr;
  std::string path_;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  Statistics stats_;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::map<std::uint16_t, std::uint32_t> sequence_;
  std::unique_ptr<Impl> impl_;
  bool closed_ = false;
};

// A file read from its start. Truncated files (a writer killed mid-chunk) are read up to their last
// whole record; truncated() then says so.
class Reader {
 public:
  // Throws std::runtime_error when the file cannot be opened or does not start with MCAP's magic.
  explicit Reader(const std::string& path);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // The next message in file order; false at the end of the data.
  bool next(Message& out);
  // Everything seen so far (all of it once next() returned false).
  const std::string& profile() const { return profile_; }
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }
  const std::vector<Metadata>& metadata() const { return metadata_; }
  // The summary's statistics, when the file has a summary (read at the end of the data).
  const std::optional<Statistics>& summary_statistics() const { return summary_stats_; }
  bool truncated() const { return truncated_; }    // it ended before its footer
  int bad_chunks() const { return bad_chunks_; }   // chunks skipped: CRC mismatch or undecodable
  bool has_footer() const { return footer_; }

 private:
  bool read_record(std::uint8_t& op, std::string& body);
  void on_record(std::uint8_t op, const std::string& body, bool in_chunk);
  std::FILE* file_ = nullptr;
  std::string profile_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<Metadata> metadata_;
  std::optional<Statistics> summary_stats_;
  std::vector<Message> pending_;  // the messages of the chunk being read
  std::size_t pending_at_ = 0;
  bool truncated_ = false, footer_ = false, done_ = false, in_summary_ = false;
  int bad_chunks_ = 0;
};

// Writes `out` with every schema, channel, metadata record and message `in` holds (up to its last
// whole record), and a complete summary. Returns how many messages it kept. Throws
// std::runtime_error when `in` is no MCAP file or `out` cannot be written.
std::uint64_t recover(const std::string& in, const std::string& out, const WriterOptions& options = {});

}  // namespace mri::mcap
