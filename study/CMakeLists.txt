# The parametric study: sweep files (the product of axes), the resumable HDF5 table they run into,
# the analysis of such a table, and (with ICEDEM_MPI) the sweep over MPI ranks; and the built-in
# case studies of `icedem study NAME`, one data file each in studies/ (case_study.h), their tables
# (case_report.h) and the resolution study's calibrations (resolution.h, on calibrate/workflow).
set(STUDY_SOURCES sweep.cpp sweep_runner.cpp analysis.cpp case_study.cpp case_report.cpp resolution.cpp)
if(ICEDEM_MPI)
  list(APPEND STUDY_SOURCES sweep_mpi.cpp)
endif()
add_library(icedem_study STATIC ${STUDY_SOURCES})
target_include_directories(icedem_study PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icedem_study PUBLIC icedem_dem icedem_io icedem_parallel icedem_calibrate)
target_compile_definitions(icedem_study PRIVATE ICEDEM_STUDIES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/studies")
if(ICEDEM_MPI)
  target_link_libraries(icedem_study PUBLIC icedem_mpi)
endif()
