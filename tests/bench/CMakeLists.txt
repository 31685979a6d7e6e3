# Benchmarks: they print figures against a baseline measured in the same run; they are not tests.
# Run them all with tests/bench/run.
add_executable(mri_bench_dds_latency dds_latency.cpp)
target_link_libraries(mri_bench_dds_latency PRIVATE mri_dds)

find_package(octomap REQUIRED)
add_executable(mri_bench_admittance admittance_bench.cpp)
target_link_libraries(mri_bench_admittance PRIVATE mri_admittance_lib mri_dds octomap octomath)
target_include_directories(mri_bench_admittance PRIVATE ${OCTOMAP_INCLUDE_DIRS})
add_dependencies(mri_bench_admittance mri_admittance mri_dds_peer mri)

add_executable(mri_bench_mapping mapping_bench.cpp)
target_link_libraries(mri_bench_mapping PRIVATE mri_mapping_lib mri_sim_lib mri_dds)
add_dependencies(mri_bench_mapping mri_mapping)

add_executable(mri_bench_planning planning_bench.cpp)
target_link_libraries(mri_bench_planning PRIVATE mri_planning_lib octomap octomath)
target_include_directories(mri_bench_planning SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})

find_package(nlohmann_json 3 REQUIRED)
add_executable(mri_bench_gateway gateway_bench.cpp)
target_link_libraries(mri_bench_gateway PRIVATE mri_dds nlohmann_json::nlohmann_json Threads::Threads)
add_dependencies(mri_bench_gateway mri_headset_gateway)

add_executable(mri_bench_foxglove foxglove_bench.cpp)
target_link_libraries(mri_bench_foxglove PRIVATE mri_dds nlohmann_json::nlohmann_json Threads::Threads)
add_dependencies(mri_bench_foxglove mri_headset_gateway mri_foxglove)
