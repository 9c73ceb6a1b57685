cmake_minimum_required(VERSION 3.22)
project(pixtrace VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(PIXTRACE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PIXTRACE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PIXTRACE_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(PIXTRACE_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang; scripts/fuzz.sh)" OFF)

if(PIXTRACE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PIXTRACE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PIXTRACE_FUZZ needs clang (configure with CC=clang-14 CXX=clang++-14)")
  endif()
  # Everything is instrumented for coverage and checked by the sanitizers; only the fuzz
  # targets link libFuzzer's main (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenEXR 3 REQUIRED)
find_package(Imath REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
find_package(PNG REQUIRED)
find_package(hwy 1.0 REQUIRED)  # Google Highway: the filter's SIMD block tracer, dispatched at run time

# The library: one static target per pipeline stage, in the order of the stack; a stage
# links only the stages below it, and its third-party libraries PRIVATE unless its
# headers expose them, so the layers are kept by the build, not by convention.
# pixtrace::pixtrace is all of them.
include(GNUInstallDirs)
function(pixtrace_stage name)
  cmake_parse_arguments(STAGE "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_library(pixtrace_${name} STATIC ${sources})
  add_library(pixtrace::${name} ALIAS pixtrace_${name})
  set_target_properties(pixtrace_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(pixtrace_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(pixtrace_${name} PRIVATE -Wall -Wextra)
  target_link_libraries(pixtrace_${name} PUBLIC ${STAGE_PUBLIC} PRIVATE ${STAGE_PRIVATE})
  set_property(GLOBAL APPEND PROPERTY PIXTRACE_STAGES pixtrace_${name})
endfunction()
set(PIXTRACE_STB PkgConfig::STB)
set(PIXTRACE_TINYGLTF TinyGLTF::TinyGLTF)

add_subdirectory(src/pixtrace/core)
add_subdirectory(src/pixtrace/scene)
add_subdirectory(src/pixtrace/shade)
add_subdirectory(src/pixtrace/gbuffer)
add_subdirectory(src/pixtrace/render)
add_subdirectory(src/pixtrace/filter)
add_subdirectory(src/pixtrace/pipeline)
add_subdirectory(src/pixtrace/eval)

add_library(pixtrace INTERFACE)
add_library(pixtrace::pixtrace ALIAS pixtrace)
get_property(PIXTRACE_STAGE_TARGETS GLOBAL PROPERTY PIXTRACE_STAGES)
target_link_libraries(pixtrace INTERFACE ${PIXTRACE_STAGE_TARGETS})

# `cmake --install`: headers, the stage libraries and pixtraceConfig.cmake, so that another
# project's find_package(pixtrace CONFIG) gives pixtrace::pixtrace with its dependencies found.
include(CMakePackageConfigHelpers)
install(TARGETS pixtrace ${PIXTRACE_STAGE_TARGETS} EXPORT pixtraceTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY src/pixtrace DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(EXPORT pixtraceTargets NAMESPACE pixtrace:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pixtrace)
configure_package_config_file(cmake/pixtraceConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/pixtraceConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pixtrace)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pixtraceConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pixtraceConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/pixtraceConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pixtrace)

add_subdirectory(apps/pixtrace)

if(PIXTRACE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(PIXTRACE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(PIXTRACE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
