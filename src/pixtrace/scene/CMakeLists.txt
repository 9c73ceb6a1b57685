# Sources of the scene stage (every .cpp in this folder).
file(GLOB STAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(pixtrace PRIVATE ${STAGE_SOURCES})
