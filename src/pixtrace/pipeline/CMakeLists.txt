# The pipeline stage: sequences on disk, resumable per-frame records, the main job in one
# process, and farm jobs (every .cpp in this folder).
pixtrace_stage(pipeline PUBLIC pixtrace_filter PRIVATE pixtrace_render TBB::tbb fmt::fmt nlohmann_json::nlohmann_json)
