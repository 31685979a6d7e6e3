#include "bag_cmd.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "bag/bag.hpp"
#include "dds/dds_config.hpp"

namespace mri::tools {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

void record_usage() {
  std::cerr << "usage: mri record [topic...] -o run.mcap [--compression zstd|lz4|none] [--duration S]\n"
               "       mri record --recover run.mcap [-o fixed.mcap]\n"
               "common: [--domain ID] [--namespace NS] [--profile PARTICIPANT_PROFILE]\n"
               "Records the pipeline's topics (all of them when none is named; names relative to the\n"
               "namespace, e.g. robot/odometry) until Ctrl-C or --duration. --recover completes a file\n"
               "whose recorder was killed (in place unless -o names another file).\n";
}

void play_usage() {
  std::cerr << "usage: mri play run.mcap [--rate R] [--topics t1,t2,...] [--loop] [--into-namespace NS]\n"
               "common: [--domain ID] [--namespace NS] [--profile PARTICIPANT_PROFILE]\n"
               "Republishes a recording with its recorded timing (R times as fast; 0: as fast as it can) and\n"
               "each topic's recorded QoS.\n";
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at <= s.size()) {
    const std::size_t comma = s.find(',', at);
    const std::string part = s.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    if (!part.empty()) out.push_back(part);
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  return out;
}

// The value after option argv[i], moving i onto it.
std::string option_value(int argc, char** argv, int& i) {
  if (i + 1 >= argc) throw std::invalid_argument(std::string(argv[i]) + " needs a value");
  return argv[++i];
}

struct Common {
  dds::DdsConfig dds;
  // Consumes --domain, --namespace, --profile; true when argv[i] was one of them.
  bool take(int argc, char** argv, int& i) {
    const std::string a = argv[i];
    if (a != "--domain" && a != "--namespace" && a != "--profile") return false;
    const std::string v = option_value(argc, argv, i);
    if (a == "--domain") dds.domain_id = std::stoi(v);
    else if (a == "--namespace") dds.ns = v;
    else dds.participant_profile = v;
    return true;
  }
};

int recover_file(const std::string& in, std::string out) {
  const bool in_place = out.empty() || out == in;
  const std::string target = in_place ? in + ".recovering" : out;
  const std::uint64_t n = mcap::recover(in, target);
  if (in_place) std::filesystem::rename(target, in);
  std::cout << "mri record --recover: " << n << " messages in " << (in_place ? in : out) << "\n";
  return 0;
}

}  // namespace

int record_command(int argc, char** argv) {
  try {
    Common c;
    c.dds.apply_environment();
    std::string output, recover, compression = "zstd";
    double duration_s = 0;
    std::vector<std::string> names;
    for (int i = 0; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&] { return option_value(argc, argv, i); };
      if (c.take(argc, argv, i)) continue;
      if (a == "-o" || a == "--output") output = value();
      else if (a == "--recover") recover = value();
      else if (a == "--compression") compression = value();
      else if (a == "--duration") duration_s = std::stod(value());
      else if (a == "-h" || a == "--help") return record_usage(), 0;
      else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option " + a);
      else names.push_back(a);
    }
    if (!recover.empty()) return recover_file(recover, output);
    if (output.empty()) throw std::invalid_argument("-o run.mcap is required");
    if (!dds::valid_namespace(c.dds.ns)) throw std::invalid_argument("bad namespace '" + c.dds.ns + "'");
    std::vector<const dds::TopicRow*> topics;
    if (names.empty())
      for (const auto& t : dds::pipeline_topics()) topics.push_back(&t);
    for (const auto& n : names) {
      const std::string rel = n.rfind(c.dds.ns + "/", 0) == 0 ? n.substr(c.dds.ns.size() + 1) : n;
      const dds::TopicRow* t = dds::pipeline_topic(rel);
      if (!t) throw std::invalid_argument("no pipeline topic '" + n + "' (mri topic list shows them)");
      topics.push_back(t);
    }
    bag::RecordOptions o;
    o.mcap.compression = mcap::parse_compression(compression);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    dds::Participant participant(c.dds, "mri_record");
    SystemClock clock;
    o.metadata.push_back({"mri.recording", {{"namespace", c.dds.ns}, {"start_ns", std::to_string(clock.now_ns())}}});
    bag::Recorder rec(participant, topics, output, clock, o);
    std::cerr << "mri record: " << topics.size() << " topics into " << output << " (Ctrl-C stops)\n";
    const auto start = std::chrono::steady_clock::now();
    while (!g_stop.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const bag::RecordStats s = rec.stats();
      std::fprintf(stderr, "\r  %6.1f s  %8llu messages  %8.1f MB%s", t, static_cast<unsigned long long>(s.messages), s.bytes / 1e6,
                   s.dropped ? ("  " + std::to_string(s.dropped) + " dropped").c_str() : "");
      if (duration_s > 0 && t >= duration_s) break;
    }
    rec.close();
    const bag::RecordStats s = rec.stats();
    std::fprintf(stderr, "\nmri record: %llu messages, %.1f MB of samples, %llu dropped, in %s\n", static_cast<unsigned long long>(s.messages),
                 s.bytes / 1e6, static_cast<unsigned long long>(s.dropped), output.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mri record: " << e.what() << "\n";
    record_usage();
    return 64;
  }
}

int play_command(int argc, char** argv) {
  try {
    Common c;
    c.dds.apply_environment();
    std::string file;
    bag::PlayOptions o;
    for (int i = 0; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&] { return option_value(argc, argv, i); };
      if (c.take(argc, argv, i)) continue;
      if (a == "--rate") {
        o.rate = std::stod(value());
        if (!(o.rate >= 0)) throw std::invalid_argument("--rate must be >= 0");
      } else if (a == "--topics") o.topics = split(value());
      else if (a == "--loop") o.loop = true;
      else if (a == "--into-namespace") o.ns = value();
      else if (a == "-h" || a == "--help") return play_usage(), 0;
      else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option " + a);
      else if (file.empty()) file = a;
      else throw std::invalid_argument("unexpected argument " + a);
    }
    if (file.empty()) throw std::invalid_argument("missing run.mcap");
    if (!o.ns.empty() && !dds::valid_namespace(o.ns)) throw std::invalid_argument("bad namespace '" + o.ns + "'");
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    dds::Participant participant(c.dds, "mri_play");
    const bag::PlayStats s = bag::play(participant, file, o, g_stop, [](double done, double total) {
      std::fprintf(stderr, "\r  %7.1f / %.1f s", done, total);
    });
    std::fprintf(stderr, "\nmri play: %llu messages%s\n", static_cast<unsigned long long>(s.messages),
                 s.loops > 1 ? (", " + std::to_string(s.loops) + " loops").c_str() : "");
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mri play: " << e.what() << "\n";
    play_usage();
    return 64;
  }
}

}  // namespace mri::tools
