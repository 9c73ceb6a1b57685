# Unit and integration tests: every tests/test_*.cpp is its own executable, so ctest runs them in parallel.
include(GoogleTest)
file(GLOB PIXTRACE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_library(pixtrace_test_support STATIC support/test_support.cpp)
target_link_libraries(pixtrace_test_support PUBLIC pixtrace GTest::gtest OpenEXR::OpenEXR TBB::tbb fmt::fmt)
target_include_directories(pixtrace_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(pixtrace_test_support PUBLIC
  PIXTRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PIXTRACE_CLI="$<TARGET_FILE:pixtrace_cli>"
  PIXTRACE_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared"
  PIXTRACE_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test-output")
foreach(src ${PIXTRACE_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pixtrace_test_support GTest::gtest_main)
  add_dependencies(${name} pixtrace_cli)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endforeach()

# `pixtrace farm` on a real single-node Slurm cluster the script starts itself (label farm);
# exit 77 = skipped (no slurm-wlm/munge, not root, or the daemons cannot start here).
add_test(NAME FarmSlurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/farm/slurm_test.sh $<TARGET_FILE:pixtrace_cli>)
set_tests_properties(FarmSlurm PROPERTIES LABELS farm SKIP_RETURN_CODE 77 TIMEOUT 240 RUN_SERIAL TRUE)
