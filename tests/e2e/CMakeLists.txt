# End-to-end: every scenario through `mri sim`, the command a user types. They run one at a time and
# alone (RUN_SERIAL): each starts seven processes that keep real time on a 2-core machine.
#   mri_e2e(<test name> <scenario> <DDS domain> [mode])   mode: secured | px4 | faults | load (run_scenario.sh)
function(mri_e2e name scenario domain)
  add_test(NAME e2e.${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_scenario.sh $<TARGET_FILE_DIR:mri> ${scenario}
                   ${CMAKE_BINARY_DIR}/e2e/${name} ${ARGN})
  set_tests_properties(e2e.${name} PROPERTIES
    LABELS e2e
    RUN_SERIAL TRUE
    TIMEOUT 400
    ENVIRONMENT "MRI_DOMAIN_ID=${domain};MRI_NAMESPACE=/e2e_${name}")
endfunction()

set(domain 180)
foreach(scenario fpvi_force_field apvi_narrow_gap two_rooms default adversarial_person headset_link_drop soak unseen_walls)
  math(EXPR domain "${domain} + 1")
  mri_e2e(${scenario} ${scenario} ${domain})
endforeach()

# DDS Security on in every process: each authenticates with its own identity, every topic's data is
# encrypted.
mri_e2e(apvi_narrow_gap_secured apvi_narrow_gap 190 secured)
# The simulator standing in for PX4 (NED, PX4's topics and offboard rules), the PX4 bridge in the loop.
mri_e2e(apvi_narrow_gap_px4 apvi_narrow_gap 191 px4)
# Every service killed in turn during a flight (the scenario's `faults`), and no stale shared memory after.
mri_e2e(process_faults process_faults 192 faults)
# Under load: the camera at twice its rate and points, 10 extra map clients. It must still pass and
# lose no control sample; tests/bench/load compares the latencies with the unloaded run.
mri_e2e(fpvi_force_field_load fpvi_force_field 193 load)

# The randomised campaign at the shipped settings: 200 closed-loop episodes on simulated time (walls
# with doors, boxes, pillars, floor and ceilings; drags into and behind them, FPVI and APVI). Any
# collision fails it; the JSON and HTML summary are kept beside the scenario runs.
add_test(NAME e2e.campaign_200
         COMMAND $<TARGET_FILE:mri> campaign --episodes 200 --seed 1 --jobs 2 --out ${CMAKE_BINARY_DIR}/e2e/campaign_200)
set_tests_properties(e2e.campaign_200 PROPERTIES LABELS e2e RUN_SERIAL TRUE TIMEOUT 1200)
# The collision a longer campaign found (seed 1169: a box face that grazing rays had cleared from the
# map); the replay fails on any collision.
add_test(NAME e2e.campaign_seed_1169 COMMAND $<TARGET_FILE:mri> campaign --replay 1169)
set_tests_properties(e2e.campaign_seed_1169 PROPERTIES LABELS e2e TIMEOUT 300)
