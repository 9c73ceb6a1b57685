# The core stage: math, images, files, progress (every .cpp in this folder).
pixtrace_stage(core PRIVATE OpenEXR::OpenEXR Imath::Imath PNG::PNG ${PIXTRACE_STB})
