add_subdirectory(support)
add_subdirectory(unit)
add_subdirectory(dds)
add_subdirectory(bench)
add_subdirectory(e2e)
add_subdirectory(deploy)

# The libFuzzer targets (built with clang by the script), a short bounded run of each.
add_test(NAME fuzz.short COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run 15)
set_tests_properties(fuzz.short PROPERTIES LABELS fuzz RUN_SERIAL TRUE TIMEOUT 900
                     ENVIRONMENT "MRI_FUZZ_BUILD_DIR=${CMAKE_BINARY_DIR}/fuzz")
