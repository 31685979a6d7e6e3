add_subdirectory(admittance)
add_subdirectory(tools)
