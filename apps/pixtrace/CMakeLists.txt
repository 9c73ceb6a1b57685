# The thin command-line front end: one file per command group.
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(pixtrace_cli ${CLI_SOURCES})
set_target_properties(pixtrace_cli PROPERTIES OUTPUT_NAME pixtrace RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_link_libraries(pixtrace_cli PRIVATE pixtrace CLI11::CLI11)
