# Sources of the shade stage (the luminance function, shadow maps and stored shadow buffers) (every .cpp in this folder).
file(GLOB STAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(pixtrace PRIVATE ${STAGE_SOURCES})
