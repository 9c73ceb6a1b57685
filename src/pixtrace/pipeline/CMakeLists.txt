# The pipeline stage: sequences on disk and the main job in one process (every .cpp in this folder).
pixtrace_stage(pipeline PUBLIC pixtrace_filter PRIVATE pixtrace_render TBB::tbb nlohmann_json::nlohmann_json)
