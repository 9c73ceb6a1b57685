# The render stage: the Embree ray tracer (every .cpp in this folder).
pixtrace_stage(render PUBLIC pixtrace_gbuffer PRIVATE embree TBB::tbb)
