// Config of the admittance service: the controller's parameters plus the loop rate.
#pragma once

#include "config/config.hpp"
#include "controller.hpp"

namespace mri::admittance {

struct AdmittanceConfig {
  double rate_hz = 100;
  // > 0: the control loop runs SCHED_FIFO at this priority (needs CAP_SYS_NICE, which the board's unit
  // grants; without it the loop warns once and runs at normal priority). 0: normal priority.
  int loop_priority = 50;
  double robot_radius_m = 0.2;
  double obstacle_margin_m = 0.05;
  std::size_t max_path_points = 2000;
  ControllerParams controller;

  // Reads the `admittance` section; throws config::Error naming the bad key and value.
  void load(config::Node node);
};

}  // namespace mri::admittance
