# End-to-end: every scenario through `mri sim`, the command a user types. They run one at a time and
# alone (RUN_SERIAL): each starts seven processes that keep real time on a 2-core machine.
set(MRI_E2E_SCENARIOS fpvi_force_field apvi_narrow_gap two_rooms default adversarial_person headset_link_drop soak)
set(domain 180)
foreach(scenario IN LISTS MRI_E2E_SCENARIOS)
  math(EXPR domain "${domain} + 1")
  add_test(NAME e2e.${scenario}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_scenario.sh $<TARGET_FILE_DIR:mri> ${scenario}
                   ${CMAKE_BINARY_DIR}/e2e/${scenario})
  set_tests_properties(e2e.${scenario} PROPERTIES
    LABELS e2e
    RUN_SERIAL TRUE
    TIMEOUT 400
    ENVIRONMENT "MRI_DOMAIN_ID=${domain};MRI_NAMESPACE=/e2e_${scenario}")
endforeach()

# The same scenario with DDS Security on in every process: each authenticates with its own identity,
# and every topic's data is encrypted.
add_test(NAME e2e.apvi_narrow_gap_secured
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_scenario.sh $<TARGET_FILE_DIR:mri> apvi_narrow_gap
                 ${CMAKE_BINARY_DIR}/e2e/apvi_narrow_gap_secured secured)
set_tests_properties(e2e.apvi_narrow_gap_secured PROPERTIES
  LABELS e2e
  RUN_SERIAL TRUE
  TIMEOUT 400
  ENVIRONMENT "MRI_DOMAIN_ID=190;MRI_NAMESPACE=/e2e_secured")

# The same scenario with the simulator standing in for PX4 (NED, PX4's topics and offboard rules)
# and the PX4 bridge in the loop.
add_test(NAME e2e.apvi_narrow_gap_px4
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_scenario.sh $<TARGET_FILE_DIR:mri> apvi_narrow_gap
                 ${CMAKE_BINARY_DIR}/e2e/apvi_narrow_gap_px4 px4)
set_tests_properties(e2e.apvi_narrow_gap_px4 PROPERTIES
  LABELS e2e
  RUN_SERIAL TRUE
  TIMEOUT 400
  ENVIRONMENT "MRI_DOMAIN_ID=191;MRI_NAMESPACE=/e2e_px4")

# Every service killed in turn during a flight (the scenario's `faults`), and no stale shared memory after.
add_test(NAME e2e.process_faults
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_scenario.sh $<TARGET_FILE_DIR:mri> process_faults
                 ${CMAKE_BINARY_DIR}/e2e/process_faults faults)
set_tests_properties(e2e.process_faults PROPERTIES
  LABELS e2e
  RUN_SERIAL TRUE
  TIMEOUT 400
  ENVIRONMENT "MRI_DOMAIN_ID=192;MRI_NAMESPACE=/e2e_faults")

# The same scenario under load: the camera at twice its rate and points, 10 extra map clients. It must
# still pass and lose no control sample; tests/bench/load compares the latencies with the unloaded run.
add_test(NAME e2e.fpvi_force_field_load
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_scenario.sh $<TARGET_FILE_DIR:mri> fpvi_force_field
                 ${CMAKE_BINARY_DIR}/e2e/fpvi_force_field_load load)
set_tests_properties(e2e.fpvi_force_field_load PROPERTIES
  LABELS e2e
  RUN_SERIAL TRUE
  TIMEOUT 400
  ENVIRONMENT "MRI_DOMAIN_ID=193;MRI_NAMESPACE=/e2e_load")
