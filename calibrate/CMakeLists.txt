# Calibration: the kernel as a black-box objective, NLopt and Ceres optimisers.
file(GLOB CALIBRATE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(icedem_calibrate STATIC ${CALIBRATE_SOURCES})
target_include_directories(icedem_calibrate PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icedem_calibrate PUBLIC icedem_dem icedem_io icedem_datasets NLopt::nlopt Ceres::ceres)
