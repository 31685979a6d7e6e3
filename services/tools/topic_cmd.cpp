#include "topic_cmd.hpp"

#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include "dds/endpoint.hpp"
#include "topic_graph.hpp"
#include "type_registry.hpp"

namespace mri::tools {

using namespace eprosima::fastdds::dds;

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

struct TopicOptions {
  dds::DdsConfig dds;
  double discovery_s = 2.0;  // list: how long to listen; echo/hz: how long to wait for a writer
  double duration_s = 0;     // hz/echo: stop after this long (0 = until Ctrl-C)
  long count = 0;            // echo: stop after this many samples (0 = no limit)
  std::size_t max_elements = 16;
  std::string topic;
};

void usage() {
  std::cerr << "usage: mri topic list [--wait S]\n"
               "       mri topic echo <topic> [--count N] [--duration S] [--max-elements N] [--wait S]\n"
               "       mri topic hz <topic> [--duration S] [--wait S]\n"
               "common: [--domain ID] [--namespace NS] [--profile PARTICIPANT_PROFILE]\n"
               "<topic> is relative to the namespace (control/setpoint), absolute (/mri/control/setpoint)\n"
               "or a wire name (rt/mri/control/setpoint).\n";
}

bool parse(int argc, char** argv, TopicOptions& o, bool needs_topic) {
  o.dds.apply_environment();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--domain") o.dds.domain_id = std::stoi(value());
    else if (a == "--namespace") o.dds.ns = value();
    else if (a == "--profile") o.dds.participant_profile = value();
    else if (a == "--wait") o.discovery_s = std::stod(value());
    else if (a == "--duration") o.duration_s = std::stod(value());
    else if (a == "--count") o.count = std::stol(value());
    else if (a == "--max-elements") o.max_elements = static_cast<std::size_t>(std::stoul(value()));
    else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option " + a);
    else if (o.topic.empty()) o.topic = a;
    else throw std::invalid_argument("unexpected argument " + a);
  }
  if (needs_topic && o.topic.empty()) throw std::invalid_argument("missing <topic>");
  if (!dds::valid_namespace(o.dds.ns)) throw std::invalid_argument("bad namespace '" + o.dds.ns + "'");
  return true;
}

std::string to_wire(const TopicOptions& o) {
  if (o.topic.rfind("rt/", 0) == 0) return o.topic;
  return dds::wire_topic_name(o.dds.ns, o.topic);
}

std::string ros_topic_name(const std::string& wire) { return wire.rfind("rt/", 0) == 0 ? wire.substr(2) : wire; }

int list(const TopicOptions& o) {
  TopicGraph graph;
  dds::Participant participant(o.dds, "mri_topic_list", nullptr, &graph);
  std::this_thread::sleep_for(std::chrono::duration<double>(o.discovery_s));
  const auto topics = graph.topics();
  for (const auto& t : topics) {
    bool reliable = false, transient = false;
    for (const auto& [g, w] : t.writers) {
      reliable |= w.reliable;
      transient |= w.transient_local;
    }
    std::printf("%-34s %-40s %s  writers %zu  readers %zu  %s %s\n", ros_topic_name(t.name).c_str(),
                t.type_name.c_str(), ros_type_name(t.type_name).c_str(), t.writers.size(), t.readers.size(),
                t.writers.empty() ? "-" : (reliable ? "reliable" : "best_effort"),
                t.writers.empty() ? "" : (transient ? "transient_local" : "volatile"));
  }
  if (topics.empty()) std::fprintf(stderr, "no topics seen on domain %d in %.1f s\n", o.dds.domain_id, o.discovery_s);
  return 0;
}

// A reader whose QoS matches whatever the discovered writers offer.
DataReaderQos matching_qos(const TopicInfo& info) {
  DataReaderQos qos = DATAREADER_QOS_DEFAULT;
  bool all_reliable = true, all_transient = true;
  for (const auto& [g, w] : info.writers) {
    all_reliable &= w.reliable;
    all_transient &= w.transient_local;
  }
  qos.reliability().kind = all_reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = all_transient && all_reliable ? TRANSIENT_LOCAL_DURABILITY_QOS : VOLATILE_DURABILITY_QOS;
  qos.history().kind = KEEP_LAST_HISTORY_QOS;
  qos.history().depth = 10;
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  return qos;
}

template <class OnSample>
int subscribe(const TopicOptions& o, const char* participant_name, OnSample on_sample) {
  const std::string wire = to_wire(o);
  TopicGraph graph;
  dds::Participant participant(o.dds, participant_name, nullptr, &graph);
  TopicInfo info;
  if (!graph.wait_for_writer(wire, std::chrono::milliseconds(static_cast<long>(o.discovery_s * 1000)), info)) {
    std::fprintf(stderr, "no writer of %s seen on domain %d in %.1f s\n", ros_topic_name(wire).c_str(),
                 o.dds.domain_id, o.discovery_s);
    return 2;
  }
  const TypeEntry* type = find_type(info.type_name);
  if (!type) {
    std::fprintf(stderr, "%s has type %s, which this tool does not know\n", wire.c_str(), info.type_name.c_str());
    return 2;
  }
  std::atomic<long> received{0};
  std::atomic<bool> done{false};
  auto sample = type->make_sample();
  auto type_support = type->type_support();
  dds::ReaderBase reader(
      participant, wire, type_support, matching_qos(info),
      [&](dds::ReaderBase& self) {
        while (!done.load() && self.take_untyped(sample.get())) {
          const auto size = type_support->getSerializedSizeProvider(sample.get())();
          on_sample(*type, sample.get(), static_cast<std::size_t>(size));
          if (o.count > 0 && ++received >= o.count) done.store(true);
        }
      },
      {});
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop.load() && !done.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (o.duration_s > 0 && std::chrono::steady_clock::now() - start > std::chrono::duration<double>(o.duration_s)) break;
  }
  done.store(true);
  return 0;
}

int echo(const TopicOptions& o) {
  return subscribe(o, "mri_topic_echo", [&](const TypeEntry& type, const void* sample, std::size_t) {
    std::fputs(type.to_yaml(sample, o.max_elements).c_str(), stdout);
    std::fputs("---\n", stdout);
    std::fflush(stdout);
  });
}

int hz(const TopicOptions& o) {
  std::mutex mutex;
  std::vector<double> periods;  // s, since the previous report
  std::vector<double> all_periods;
  double bytes = 0;
  long samples = 0;
  std::chrono::steady_clock::time_point last{}, last_report = std::chrono::steady_clock::now();
  auto report = [&](bool final) {
    std::lock_guard<std::mutex> lock(mutex);
    const auto& p = final ? all_periods : periods;
    if (p.empty()) {
      if (!final) std::printf("no new samples\n");
      return;
    }
    double sum = 0, sq = 0, mn = p[0], mx = p[0];
    for (double v : p) {
      sum += v;
      sq += v * v;
      mn = std::min(mn, v);
      mx = std::max(mx, v);
    }
    const double mean = sum / static_cast<double>(p.size());
    const double sd = std::sqrt(std::max(0.0, sq / static_cast<double>(p.size()) - mean * mean));
    std::printf("%saverage rate: %.3f Hz  period min %.4f s  max %.4f s  jitter (std dev) %.4f s  "
                "window %zu  mean size %.0f B\n",
                final ? "overall " : "", 1.0 / mean, mn, mx, sd, p.size(), samples ? bytes / samples : 0.0);
    std::fflush(stdout);
    periods.clear();
  };
  std::atomic<bool> stop_reports{false};
  std::thread reporter([&] {
    while (!stop_reports.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (std::chrono::steady_clock::now() - last_report >= std::chrono::seconds(1)) {
        report(false);
        last_report = std::chrono::steady_clock::now();
      }
    }
  });
  const int rc = subscribe(o, "mri_topic_hz", [&](const TypeEntry&, const void*, std::size_t size) {
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex);
    if (last.time_since_epoch().count() != 0) {
      const double dt = std::chrono::duration<double>(now - last).count();
      periods.push_back(dt);
      all_periods.push_back(dt);
    }
    last = now;
    bytes += static_cast<double>(size);
    ++samples;
  });
  stop_reports.store(true);
  reporter.join();
  if (rc == 0) report(true);
  return rc;
}
}  // namespace

int topic_command(int argc, char** argv) {
  if (argc < 1) {
    usage();
    return 64;
  }
  const std::string verb = argv[0];
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  TopicOptions o;
  try {
    parse(argc, argv, o, verb != "list");
  } catch (const std::exception& e) {
    std::cerr << "mri topic " << verb << ": " << e.what() << "\n";
    usage();
    return 64;
  }
  try {
    if (verb == "list") return list(o);
    if (verb == "echo") return echo(o);
    if (verb == "hz") return hz(o);
  } catch (const std::exception& e) {
    std::cerr << "mri topic " << verb << ": " << e.what() << "\n";
    return 1;
  }
  usage();
  return 64;
}

}  // namespace mri::tools
