# The scene stage: the scene model, animation and loaders (every .cpp in this folder).
pixtrace_stage(scene PUBLIC pixtrace_core nlohmann_json::nlohmann_json
  PRIVATE tinyobjloader::tinyobjloader ${PIXTRACE_TINYGLTF} ${PIXTRACE_STB})
# meshgen finds the Newell teapot in the source tree when run from a build tree.
target_compile_definitions(pixtrace_scene PRIVATE PIXTRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
