# libFuzzer targets for every input reader (issue 8). A project of its own, configured with clang:
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang
#   cmake --build build-fuzz
# `make fuzz` at the top does that and runs each target for FUZZ_SECONDS (fuzz/run_fuzzers.sh).
# The readers and everything they call are compiled here with ASan, UBSan and the fuzzer's
# coverage; toml++ is compiled header-only into them, so its parser is instrumented too (the
# Debian shared library is not).
cmake_minimum_required(VERSION 3.22)
project(icedem_fuzz LANGUAGES C CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

get_filename_component(ICEDEM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
set(SANITIZERS address,undefined)
add_compile_options(-fsanitize=${SANITIZERS},fuzzer-no-link -fno-omit-frame-pointer
                    -fno-sanitize-recover=undefined -fno-math-errno)
add_link_options(-fsanitize=${SANITIZERS})
add_compile_definitions(TOML_HEADER_ONLY=1 ICEDEM_SOURCE_DIR="${ICEDEM_ROOT}")

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)

# The kernel, io and datasets: what the scene and dataset readers need.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${ICEDEM_ROOT}/dem/*.cpp ${ICEDEM_ROOT}/dem/scenes/*.cpp
     ${ICEDEM_ROOT}/io/*.cpp ${ICEDEM_ROOT}/datasets/*.cpp)
# The wide bond kernels need their instruction-set flags (dem/CMakeLists.txt): the 2-lane one is
# what the fuzzers run.
list(FILTER CORE_SOURCES EXCLUDE REGEX "bond_kernel_avx")
add_library(fuzz_core STATIC ${CORE_SOURCES})
target_include_directories(fuzz_core PUBLIC ${ICEDEM_ROOT} ${HDF5_INCLUDE_DIRS})
target_compile_definitions(fuzz_core PUBLIC ICEDEM_DATASETS_DIR="${ICEDEM_ROOT}/datasets")
target_link_libraries(fuzz_core PUBLIC Eigen3::Eigen Threads::Threads ${HDF5_C_LIBRARIES})

function(icedem_fuzzer name)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()

icedem_fuzzer(fuzz_scene_toml fuzz_core)
icedem_fuzzer(fuzz_set_override fuzz_core)
icedem_fuzzer(fuzz_datasets_toml fuzz_core)

# The thread pool, which the sweep runner and the calibration's executor run on.
add_library(fuzz_parallel STATIC ${ICEDEM_ROOT}/parallel/thread_pool.cpp)
target_include_directories(fuzz_parallel PUBLIC ${ICEDEM_ROOT})
target_link_libraries(fuzz_parallel PUBLIC Threads::Threads)

# The sweep reader lives in study/, which needs only the core (study/CMakeLists.txt); its case
# studies read their data files from ICEDEM_STUDIES_DIR. The MPI sweep (*_mpi.cpp) is left out.
file(GLOB STUDY_SOURCES CONFIGURE_DEPENDS ${ICEDEM_ROOT}/study/*.cpp)
list(FILTER STUDY_SOURCES EXCLUDE REGEX "_mpi\\.cpp$")
add_library(fuzz_study STATIC ${STUDY_SOURCES})
target_compile_definitions(fuzz_study PRIVATE ICEDEM_STUDIES_DIR="${ICEDEM_ROOT}/study/studies")
target_link_libraries(fuzz_study PUBLIC fuzz_core fuzz_parallel)
if(EXISTS ${ICEDEM_ROOT}/study/sweep.h)
  icedem_fuzzer(fuzz_sweep_toml fuzz_study)
endif()

# The calibration readers (calibration/target TOML, pairs CSV, the journals, the result) live in
# calibrate/'s tiers (calibrate/CMakeLists.txt), which link NLopt and Ceres: these are built only
# when those are found, and when the tier has the reader. The MPI paths (*_mpi.cpp) are left out.
find_package(NLopt QUIET)
find_package(Ceres QUIET)
if(NLopt_FOUND AND Ceres_FOUND)
  set(CALIBRATE_SOURCES)
  foreach(tier problem solvers dem workflow)
    file(GLOB tier_sources CONFIGURE_DEPENDS ${ICEDEM_ROOT}/calibrate/${tier}/*.cpp)
    list(APPEND CALIBRATE_SOURCES ${tier_sources})
  endforeach()
  list(FILTER CALIBRATE_SOURCES EXCLUDE REGEX "_mpi\\.cpp$")
  add_library(fuzz_calibrate STATIC ${CALIBRATE_SOURCES})
  target_link_libraries(fuzz_calibrate PUBLIC fuzz_core fuzz_parallel NLopt::nlopt Ceres::ceres)
  if(EXISTS ${ICEDEM_ROOT}/calibrate/workflow/calibration_config.h)
    icedem_fuzzer(fuzz_calibration_toml fuzz_calibrate)
  endif()
  if(EXISTS ${ICEDEM_ROOT}/calibrate/workflow/invert.h)
    icedem_fuzzer(fuzz_pairs_csv fuzz_calibrate)
  endif()
  # The HDF5 readers: a calibration result (icedem validate RESULT.h5) and a journal (resume).
  if(EXISTS ${ICEDEM_ROOT}/calibrate/workflow/journal_check.h)
    icedem_fuzzer(fuzz_result_h5 fuzz_calibrate)
    icedem_fuzzer(fuzz_journal_h5 fuzz_calibrate)
  endif()
  # The run journal a resumed `icedem invert --journal` or `validate --journal` reads.
  if(EXISTS ${ICEDEM_ROOT}/calibrate/workflow/run_journal.h)
    icedem_fuzzer(fuzz_run_journal_h5 fuzz_calibrate)
  endif()
else()
  message(WARNING "NLopt or Ceres not found: the calibrate/ readers are not fuzzed")
endif()
