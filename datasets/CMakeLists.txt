# Target-ice data (Bohai statistics) and published ice-strength relations.
file(GLOB DATASETS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(icedem_datasets STATIC ${DATASETS_SOURCES})
target_include_directories(icedem_datasets PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(icedem_datasets PUBLIC ICEDEM_DATASETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# io/schema.h: the shared ranges, suggestions and text helpers.
target_link_libraries(icedem_datasets PUBLIC icedem_io tomlplusplus::tomlplusplus)
