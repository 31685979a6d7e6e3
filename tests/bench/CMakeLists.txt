# Benchmarks: they print figures against a baseline measured in the same run; they are not tests.
# Run them all with tests/bench/run.
add_executable(mri_bench_dds_latency dds_latency.cpp)
target_link_libraries(mri_bench_dds_latency PRIVATE mri_dds)
