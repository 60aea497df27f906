# Configuration (TOML) reading and result (HDF5 / XDMF / JSON) writing.
file(GLOB IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(icedem_io STATIC ${IO_SOURCES})
target_include_directories(icedem_io PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(icedem_io PUBLIC icedem_dem tomlplusplus::tomlplusplus ${HDF5_C_LIBRARIES})
