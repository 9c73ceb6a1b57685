# The filter stage: the pixel-tracing filter (every .cpp in this folder). It needs the ray tracer
# only for --shadows rays.
pixtrace_stage(filter PUBLIC pixtrace_gbuffer PRIVATE pixtrace_render TBB::tbb hwy::hwy)
# The block tracer (trace_simd.cpp) must give the same bits as traceSample (trace.cpp): no
# multiply-add contracted into one rounding in either, whatever the target has FMA.
set_source_files_properties(trace.cpp trace_simd.cpp primary_hits.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
