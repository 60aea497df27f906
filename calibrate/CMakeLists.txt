# Calibration, inversion and validation: the kernel as a black-box objective, NLopt and Ceres
# optimisers, and (with ICEDEM_MPI) the forward runs over MPI ranks (forward_mpi).
file(GLOB CALIBRATE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER CALIBRATE_SOURCES EXCLUDE REGEX "_mpi\\.cpp$")
if(ICEDEM_MPI)
  list(APPEND CALIBRATE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/forward_mpi.cpp)
endif()
add_library(icedem_calibrate STATIC ${CALIBRATE_SOURCES})
target_include_directories(icedem_calibrate PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icedem_calibrate PUBLIC icedem_dem icedem_io icedem_datasets icedem_parallel NLopt::nlopt
                      Ceres::ceres)
if(ICEDEM_MPI)
  target_link_libraries(icedem_calibrate PUBLIC icedem_mpi)
endif()
