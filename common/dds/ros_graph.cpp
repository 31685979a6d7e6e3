#include "dds/ros_graph.hpp"

#include <cstring>

namespace mri::dds {

namespace {
// XCDR1 little endian: alignment counts from the end of the encapsulation header.
class CdrOut {
 public:
  CdrOut() : bytes_{0x00, 0x01, 0x00, 0x00} {}
  void align(std::size_t n) {
    while ((bytes_.size() - 4) % n) bytes_.push_back(0);
  }
  void u32(std::uint32_t v) {
    align(4);
    for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void raw(const std::uint8_t* p, std::size_t n) { bytes_.insert(bytes_.end(), p, p + n); }
  void zeros(std::size_t n) { bytes_.insert(bytes_.end(), n, 0); }
  void string(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size() + 1));
    raw(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
    bytes_.push_back(0);
  }
  std::vector<std::uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<std::uint8_t> bytes_;
};

class CdrIn {
 public:
  explicit CdrIn(const std::vector<std::uint8_t>& b) : b_(b) {}
  bool header() {
    if (b_.size() < 4 || b_[0] != 0x00 || b_[1] != 0x01) return false;
    at_ = 4;
    return true;
  }
  bool u32(std::uint32_t& v) {
    while ((at_ - 4) % 4) ++at_;
    if (at_ + 4 > b_.size()) return false;
    v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(b_[at_ + i]) << (8 * i);
    at_ += 4;
    return true;
  }
  bool gid(Guid& g, std::size_t bytes) {
    if (at_ + bytes > b_.size()) return false;
    std::memcpy(g.data(), &b_[at_], g.size());
    for (std::size_t i = g.size(); i < bytes; ++i)
      if (b_[at_ + i] != 0) return false;
    at_ += bytes;
    return true;
  }
  bool string(std::string& s) {
    std::uint32_t n = 0;
    if (!u32(n) || n == 0 || at_ + n > b_.size() || b_[at_ + n - 1] != 0) return false;
    s.assign(reinterpret_cast<const char*>(&b_[at_]), n - 1);
    at_ += n;
    return true;
  }
  std::size_t left() const { return b_.size() - at_; }

 private:
  const std::vector<std::uint8_t>& b_;
  std::size_t at_ = 0;
};

void put_gid(CdrOut& out, const Guid& g, GidLayout layout) {
  out.raw(g.data(), g.size());
  out.zeros(gid_bytes(layout) - g.size());
}
}  // namespace

std::vector<std::uint8_t> participant_entities_info_cdr(const ParticipantEntities& info, GidLayout layout) {
  CdrOut out;
  put_gid(out, info.participant, layout);
  out.u32(static_cast<std::uint32_t>(info.nodes.size()));
  for (const NodeEntities& n : info.nodes) {
    out.string(n.ns);
    out.string(n.name);
    for (const auto* list : {&n.readers, &n.writers}) {
      out.u32(static_cast<std::uint32_t>(list->size()));
      for (const Guid& g : *list) put_gid(out, g, layout);
    }
  }
  return out.take();
}

bool parse_participant_entities_info_cdr(const std::vector<std::uint8_t>& cdr, GidLayout layout, ParticipantEntities& out) {
  CdrIn in(cdr);
  const std::size_t gb = gid_bytes(layout);
  std::uint32_t nodes = 0;
  if (!in.header() || !in.gid(out.participant, gb) || !in.u32(nodes)) return false;
  out.nodes.clear();
  for (std::uint32_t i = 0; i < nodes; ++i) {
    NodeEntities n;
    if (!in.string(n.ns) || !in.string(n.name)) return false;
    for (auto* list : {&n.readers, &n.writers}) {
      std::uint32_t count = 0;
      if (!in.u32(count) || count > in.left() / gb) return false;
      list->resize(count);
      for (Guid& g : *list)
        if (!in.gid(g, gb)) return false;
    }
    out.nodes.push_back(std::move(n));
  }
  return true;
}

}  // namespace mri::dds
