# libFuzzer targets over every reader of untrusted input (scripts/fuzz.sh builds and runs them).
foreach(name fuzz_gbuffer_frame fuzz_manifest fuzz_scene_json fuzz_gltf)
  add_executable(${name} ${name}.cpp fuzz_support.cpp)
  target_link_libraries(${name} PRIVATE pixtrace)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()

# The seed generator: a plain program (libFuzzer's runtime without its main).
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE pixtrace nlohmann_json::nlohmann_json ${PIXTRACE_STB})
target_link_options(fuzz_seeds PRIVATE -fsanitize=fuzzer-no-link)
set_target_properties(fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
