# One GoogleTest program per tests/test_<module>.cpp; each is a ctest entry (gtest_discover_tests
# would multiply start-up cost), labelled "slow" when its name ends in _slow.
include(GoogleTest)
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# The MPI tests (test_*_mpi.cpp: mpirun -np 2/3 --oversubscribe) exist only in an MPI build.
if(NOT ICEDEM_MPI)
  list(FILTER TEST_SOURCES EXCLUDE REGEX "_mpi\\.cpp$")
endif()
foreach(src ${TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE icedem_study icedem_calibrate icedem_parallel icedem_io icedem_datasets icedem_dem
                        GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ICEDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             ICEDEM_BINARY="$<TARGET_FILE:icedem>")
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  if(name MATCHES "_mpi$")
    target_compile_definitions(${name} PRIVATE ICEDEM_MPIEXEC="${MPIEXEC_EXECUTABLE}")
    # Spawns mpirun with 2-3 ranks: run it alone so that it does not starve the others.
    set_tests_properties(${name} PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)
  endif()
  if(name MATCHES "_slow$")
    set_tests_properties(${name} PROPERTIES LABELS slow)
  endif()
endforeach()

# The AVX objects must define nothing but the kernels (tests/cmake/check_wide_kernel_symbols.cmake).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND CMAKE_NM)
  add_test(NAME wide_kernel_symbols
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DARCHIVE=$<TARGET_FILE:icedem_dem>
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_wide_kernel_symbols.cmake)
endif()

# calibrate/ keeps its tiers: problem < solvers, dem < workflow (tests/cmake/check_tiers.cmake).
add_test(NAME calibrate_tiers COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_tiers.cmake)

# The sources are formatted as .clang-format says (tests/cmake/check_format.cmake); clang-format
# is one of the packages `make` installs.
find_program(ICEDEM_CLANG_FORMAT NAMES clang-format clang-format-14)
if(ICEDEM_CLANG_FORMAT)
  add_test(NAME clang_format
           COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${ICEDEM_CLANG_FORMAT} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_format.cmake)
else()
  message(STATUS "icedem: clang-format not found, the format check is not run")
endif()
