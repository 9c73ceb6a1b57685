# Sources of the pipeline stage (sequences on disk, and the main job in one process) (every .cpp in this folder).
file(GLOB STAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(pixtrace PRIVATE ${STAGE_SOURCES})
