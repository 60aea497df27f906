# Calibration, inversion and validation, in four tiers (README.md, "Layout"):
#   problem/   what a calibration is: parameters, the objective, the choices and their defaults,
#              the executor of forward runs; no optimiser, no DEM.
#   solvers/   the optimisers on a problem: NLopt, Ceres, the scaling method, the posterior.
#   dem/       the DEM kernel as a forward model: typed run edits, ensembles, validation runs and
#              (with ICEDEM_MPI) the forward runs over MPI ranks (forward_mpi).
#   workflow/  the jobs a user runs: the calibration config and run, its journal and result,
#              inversion of many pairs, the modulus fit.
# A tier includes only itself and the tiers below it (problem < solvers, dem < workflow); the
# ctest calibrate_tiers checks it (tests/cmake/check_tiers.cmake).
set(CALIBRATE_SOURCES)
foreach(tier problem solvers dem workflow)
  file(GLOB tier_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${tier}/*.cpp)
  list(APPEND CALIBRATE_SOURCES ${tier_sources})
endforeach()
list(FILTER CALIBRATE_SOURCES EXCLUDE REGEX "_mpi\\.cpp$")
if(ICEDEM_MPI)
  list(APPEND CALIBRATE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/dem/forward_mpi.cpp)
endif()
add_library(icedem_calibrate STATIC ${CALIBRATE_SOURCES})
target_include_directories(icedem_calibrate PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icedem_calibrate PUBLIC icedem_dem icedem_io icedem_datasets icedem_parallel NLopt::nlopt
                      Ceres::ceres)
if(ICEDEM_MPI)
  target_link_libraries(icedem_calibrate PUBLIC icedem_mpi)
endif()
