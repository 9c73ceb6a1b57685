# The filter stage: the pixel-tracing filter (every .cpp in this folder). It needs the ray tracer
# only for --shadows rays.
pixtrace_stage(filter PUBLIC pixtrace_gbuffer PRIVATE pixtrace_render TBB::tbb)
