# The DEM kernel: never depends on calibrate/ or io/.
file(GLOB DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/scenes/*.cpp)
add_library(icedem_dem STATIC ${DEM_SOURCES})
target_include_directories(icedem_dem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icedem_dem PUBLIC Eigen3::Eigen Threads::Threads)
