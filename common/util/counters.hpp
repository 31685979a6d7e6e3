// Named monotonic counters of a service, reported on `diagnostics`.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace mri {

class Counters {
 public:
  // The counter called name, created at zero on first use. The reference stays valid for the
  // lifetime of this object, so hot paths look it up once and increment it lock-free.
  std::atomic<std::uint64_t>& get(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& slot = counters_[name];
    if (!slot) slot = std::make_unique<std::atomic<std::uint64_t>>(0);
    return *slot;
  }
  void increment(const std::string& name, std::uint64_t by = 1) { get(name).fetch_add(by, std::memory_order_relaxed); }
  std::uint64_t value(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = counters_.find(name);
    return it == counters_.end() ? 0 : it->second->load(std::memory_order_relaxed);
  }
  std::vector<std::pair<std::string, std::uint64_t>> snapshot() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::pair<std::string, std::uint64_t>> out;
    out.reserve(counters_.size());
    for (const auto& [name, value] : counters_) out.emplace_back(name, value->load(std::memory_order_relaxed));
    return out;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::unique_ptr<std::atomic<std::uint64_t>>> counters_;
};

}  // namespace mri
