# The shade stage: the luminance function, shadow maps, stored shadow buffers (every .cpp in this folder).
pixtrace_stage(shade PUBLIC pixtrace_scene PRIVATE TBB::tbb OpenEXR::OpenEXR nlohmann_json::nlohmann_json)
