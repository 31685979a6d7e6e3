add_subdirectory(admittance)
add_subdirectory(mapping)
add_subdirectory(sim)
add_subdirectory(tools)
