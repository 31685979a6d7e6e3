// What a service's wire unit gives for one input message: the decoded value, or the name of the
// rejection counter that refuses it (as it appears on `diagnostics`).
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace mri::msg {

template <class T>
struct Decoded {
  std::optional<T> value;
  const char* rejected = nullptr;
  std::string detail;  // what was wrong, for the log (may be empty)
  static Decoded ok(T v) { return {std::move(v), nullptr, {}}; }
  static Decoded refuse(const char* counter, std::string detail = {}) { return {std::nullopt, counter, std::move(detail)}; }
};

}  // namespace mri::msg
