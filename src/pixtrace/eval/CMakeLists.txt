# The eval stage: metrics, baselines, reports and benchmarks (every .cpp in this folder).
pixtrace_stage(eval PUBLIC pixtrace_pipeline pixtrace_render PRIVATE TBB::tbb fmt::fmt nlohmann_json::nlohmann_json OpenEXR::OpenEXR ${PIXTRACE_STB})
