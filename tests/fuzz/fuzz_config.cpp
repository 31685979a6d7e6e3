// Any bytes as a config file: the loader and every service's config struct must either accept them
// or throw config::Error naming the key; nothing else may happen.
#include <cstddef>
#include <cstdint>
#include <string>

#include "admittance_config.hpp"
#include "bridge_config.hpp"
#include "config/config.hpp"
#include "gateway_config.hpp"
#include "mapping_config.hpp"
#include "person_script.hpp"
#include "planning_config.hpp"
#include "scenario.hpp"

namespace {
template <class Config>
void load(const std::string& text, const char* section) {
  try {
    auto root = mri::config::Node::load_string(text, "fuzz.yaml");
    Config c;
    c.load(root.child(section));
    root.finish();
  } catch (const mri::config::Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  load<mri::admittance::AdmittanceConfig>(text, "admittance");
  load<mri::mapping::MappingConfig>(text, "mapping");
  load<mri::planning::PlanningConfig>(text, "planning");
  load<mri::gateway::GatewayConfig>(text, "headset_gateway");
  load<mri::px4::BridgeConfig>(text, "px4_bridge");
  try {  // a scenario: world, drone, the person's script
    auto root = mri::config::Node::load_string(text, "fuzz.yaml");
    mri::sim::World world;
    mri::sim::load_world(root.child("world"), world);
    mri::sim::DroneStart start;
    mri::sim::load_drone(root.child("drone"), start);
    (void)mri::sim::load_script(root.child("person"));
  } catch (const mri::config::Error&) {
  }
  return 0;
}
