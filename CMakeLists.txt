cmake_minimum_required(VERSION 3.22)
project(icedem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ICEDEM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ICEDEM_BENCH "Build the Google Benchmark programs" ON)
if(ICEDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra)
# sqrt without errno: the hot loop's square roots become single instructions (~30 % faster
# bond loop, measured with bench/). Nothing in icedem reads errno.
add_compile_options(-fno-math-errno)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(Ceres REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
# MPI-distributed sweeps, calibrations and inversions (parallel/, docs/distributed.md): on by default only where an MPI is found;
# without it nothing changes (threads only).
find_package(MPI COMPONENTS C QUIET)
option(ICEDEM_MPI "Build icedem with MPI-distributed sweeps (mpirun -np N icedem sweep ...)"
       ${MPI_C_FOUND})
if(ICEDEM_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  message(STATUS "icedem: MPI sweeps on (MPI ${MPI_C_VERSION}, launcher ${MPIEXEC_EXECUTABLE})")
else()
  message(STATUS "icedem: MPI sweeps off")
endif()

# The Python module `import icedem` (python/): on wherever pybind11 and NumPy are found, for
# one interpreter: Python3_EXECUTABLE, by default Debian's /usr/bin/python3 (a pyenv or conda
# python3 first on PATH lacks Debian's h5py and numpy).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the icedem module is for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy QUIET)
set(PYBIND11_FINDPYTHON ON)  # pybind11 takes the Python3 found above
find_package(pybind11 CONFIG QUIET)
if(Python3_NumPy_FOUND AND pybind11_FOUND)
  set(ICEDEM_PYTHON_DEFAULT ON)
else()
  set(ICEDEM_PYTHON_DEFAULT OFF)
endif()
option(ICEDEM_PYTHON "Build the Python module (python/, needs pybind11-dev and python3-numpy)"
       ${ICEDEM_PYTHON_DEFAULT})
add_subdirectory(dem)
add_subdirectory(io)
add_subdirectory(datasets)
add_subdirectory(parallel)
add_subdirectory(calibrate)
add_subdirectory(study)
add_subdirectory(apps)

enable_testing()
add_subdirectory(tests)
if(ICEDEM_PYTHON)
  # The libraries the module links go into a shared object: position-independent code, without
  # semantic interposition so that calls inside them compile as they do for the (PIE) icedem
  # executable.
  foreach(lib icedem_dem icedem_io icedem_datasets icedem_parallel icedem_calibrate icedem_study)
    set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(${lib} PRIVATE -fno-semantic-interposition)
  endforeach()
  add_subdirectory(python)
endif()
if(ICEDEM_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
