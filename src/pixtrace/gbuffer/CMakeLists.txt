# The gbuffer stage: the G-buffer format, its I/O and frame sources (every .cpp in this folder).
pixtrace_stage(gbuffer PUBLIC pixtrace_shade PRIVATE OpenEXR::OpenEXR OpenEXR::OpenEXRCore TBB::tbb nlohmann_json::nlohmann_json)
