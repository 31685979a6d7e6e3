// MCAP: what the writer writes, the reader reads back byte for byte, over several chunks and with
// each compression; a file cut short is read up to its last whole chunk and recovered whole. The
// independent judge of the files is the npm reader (tests/dds/node/mcap_check.mjs).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <sys/wait.h>
#include <unistd.h>

#include "mcap/mcap.hpp"

using namespace mri::mcap;
namespace fs = std::filesystem;

namespace {

std::string temp(const std::string& name) { return (fs::temp_directory_path() / ("mri_mcap_" + std::to_string(::getpid()) + "_" + name)).string(); }

std::vector<std::uint8_t> payload(int i, std::size_t size) {
  std::vector<std::uint8_t> p(size);
  for (std::size_t k = 0; k < size; ++k) p[k] = static_cast<std::uint8_t>((i * 31 + k * 7) & 0xff);
  return p;
}

// 300 messages on two channels, 10 ms apart, 1 KiB and 100 B; chunks of at most 16 KiB.
void write_file_body(const std::string& path, Compression c, bool close) {
  WriterOptions o;
  o.compression = c;
  o.chunk_size_bytes = 16 << 10;
  Writer w(path, o);
  const auto s = w.add_schema("std_msgs/msg/String", "ros2msg", "string data\n");
  const auto a = w.add_channel(s, "/mri/a", "cdr", {{"offered_qos_profiles", "- history: 1\n"}});
  const auto b = w.add_channel(s, "/mri/b", "cdr");
  w.write_metadata("mri.recording", {{"start_ns", "1000"}});
  for (int i = 0; i < 300; ++i) {
    const auto p = payload(i, i % 2 ? 100 : 1024);
    w.write(i % 2 ? b : a, 1'000'000'000ull + i * 10'000'000ull, 999'000'000ull + i * 10'000'000ull, p.data(), p.size());
  }
  if (close) return w.close();
  // Killed here: flushed, and nothing more (no destructor runs).
  w.flush();
  ::_exit(0);
}

// Unclosed: written by a child process that flushes and exits, as a writer killed with SIGKILL.
void write_file(const std::string& path, Compression c, bool close = true) {
  if (close) return write_file_body(path, c, true);
  const pid_t child = ::fork();
  if (child == 0) {
    try {
      write_file_body(path, c, false);
    } catch (...) {
    }
    ::_exit(1);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

std::vector<Message> read_all(Reader& r) {
  std::vector<Message> out;
  Message m;
  while (r.next(m)) out.push_back(m);
  return out;
}

void expect_messages(const std::vector<Message>& got, std::size_t n) {
  ASSERT_EQ(got.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(got[i].channel_id, i % 2 ? 1 : 0) << i;
    EXPECT_EQ(got[i].sequence, i / 2 + 1) << i;
    EXPECT_EQ(got[i].log_time_ns, 1'000'000'000ull + i * 10'000'000ull) << i;
    EXPECT_EQ(got[i].publish_time_ns, 999'000'000ull + i * 10'000'000ull) << i;
    EXPECT_EQ(got[i].data, payload(static_cast<int>(i), i % 2 ? 100 : 1024)) << i;
  }
}

}  // namespace

TEST(Mcap, WhatIsWrittenIsReadBackByteForByteWithEachCompression) {
  for (Compression c : {Compression::none, Compression::zstd, Compression::lz4}) {
    SCOPED_TRACE(to_string(c));
    const std::string path = temp("roundtrip.mcap");
    write_file(path, c);
    Reader r(path);
    const auto got = read_all(r);
    expect_messages(got, 300);
    EXPECT_FALSE(r.truncated());
    EXPECT_TRUE(r.has_footer());
    EXPECT_EQ(r.bad_chunks(), 0);
    EXPECT_EQ(r.profile(), "ros2");
    ASSERT_EQ(r.schemas().size(), 1u);
    EXPECT_EQ(r.schemas().at(1).name, "std_msgs/msg/String");
    EXPECT_EQ(r.schemas().at(1).data, "string data\n");
    ASSERT_EQ(r.channels().size(), 2u);
    EXPECT_EQ(r.channels().at(0).topic, "/mri/a");
    EXPECT_EQ(r.channels().at(0).metadata.at("offered_qos_profiles"), "- history: 1\n");
    EXPECT_EQ(r.channels().at(1).message_encoding, "cdr");
    ASSERT_EQ(r.metadata().size(), 1u);
    EXPECT_EQ(r.metadata()[0].values.at("start_ns"), "1000");
    // The summary's statistics: 150 KiB of 1 KiB messages in chunks of 16 KiB is at least 9 chunks.
    ASSERT_TRUE(r.summary_statistics());
    const Statistics& s = *r.summary_statistics();
    EXPECT_EQ(s.message_count, 300u);
    EXPECT_EQ(s.channel_count, 2u);
    EXPECT_EQ(s.schema_count, 1u);
    EXPECT_EQ(s.metadata_count, 1u);
    EXPECT_GE(s.chunk_count, 9u);
    EXPECT_EQ(s.message_start_time, 1'000'000'000u);
    EXPECT_EQ(s.message_end_time, 1'000'000'000u + 299 * 10'000'000u);
    EXPECT_EQ(s.channel_message_counts.at(0), 150u);
    EXPECT_EQ(s.channel_message_counts.at(1), 150u);
    fs::remove(path);
  }
}

TEST(Mcap, AChunkSpansAtMostItsDuration) {
  const std::string path = temp("duration.mcap");
  WriterOptions o;
  o.chunk_duration_ns = 100'000'000;  // 0.1 s: ten messages 10 ms apart
  {
    Writer w(path, o);
    const auto ch = w.add_channel(0, "/t", "cdr");
    const std::uint8_t b = 1;
    for (int i = 0; i < 100; ++i) w.write(ch, i * 10'000'000ull, 0, &b, 1);
    w.close();
    EXPECT_EQ(w.statistics().chunk_count, 10u);
  }
  fs::remove(path);
}

TEST(Mcap, AFileCutShortIsReadToItsLastWholeChunkAndRecoveredWhole) {
  const std::string path = temp("cut.mcap"), fixed = temp("fixed.mcap");
  write_file(path, Compression::none, false);  // no summary, no footer: as a killed writer leaves it
  const auto whole = fs::file_size(path);
  {
    Reader r(path);
    expect_messages(read_all(r), 300);
    EXPECT_TRUE(r.truncated());
    EXPECT_FALSE(r.summary_statistics());
  }
  // Cut into the last chunk (16 KiB of records; its message indexes are under 1 KiB): its messages
  // are gone, every earlier one is there.
  fs::resize_file(path, whole - 2000);
  std::size_t kept = 0;
  {
    Reader r(path);
    const auto got = read_all(r);
    kept = got.size();
    EXPECT_TRUE(r.truncated());
    EXPECT_GT(kept, 200u);
    EXPECT_LT(kept, 300u);
    expect_messages(got, kept);
  }
  EXPECT_EQ(recover(path, fixed), kept);
  Reader r(fixed);
  expect_messages(read_all(r), kept);
  EXPECT_FALSE(r.truncated());
  ASSERT_TRUE(r.summary_statistics());
  EXPECT_EQ(r.summary_statistics()->message_count, kept);
  EXPECT_EQ(r.channels().at(0).metadata.at("offered_qos_profiles"), "- history: 1\n");
  EXPECT_EQ(r.metadata().size(), 1u);
  fs::remove(path);
  fs::remove(fixed);
}

TEST(Mcap, AChunkWhoseBytesChangedIsSkippedAndCounted) {
  const std::string path = temp("flip.mcap");
  write_file(path, Compression::none);
  {
    // Flip a byte in the middle of the first chunk's records (past the header and the schema).
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(600);
    char c = 0;
    f.read(&c, 1);
    c = static_cast<char>(c ^ 0x5a);
    f.seekp(600);
    f.write(&c, 1);
  }
  Reader r(path);
  const auto got = read_all(r);
  EXPECT_EQ(r.bad_chunks(), 1);
  EXPECT_LT(got.size(), 300u);
  EXPECT_GT(got.size(), 250u);
  fs::remove(path);
}

TEST(Mcap, NoMagicNoFile) {
  const std::string path = temp("junk.mcap");
  std::ofstream(path) << "not an mcap file";
  EXPECT_THROW(Reader{path}, std::runtime_error);
  EXPECT_THROW(parse_compression("gzip"), std::invalid_argument);
  fs::remove(path);
}
