# The DEM kernel: never depends on calibrate/ or io/.
file(GLOB DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/scenes/*.cpp)
add_library(icedem_dem STATIC ${DEM_SOURCES})
target_include_directories(icedem_dem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icedem_dem PUBLIC Eigen3::Eigen Threads::Threads)

# The wide bond kernels (dem/bond_kernel.h): compiled for AVX2 and AVX-512F, chosen at run time.
# No FMA contraction: a fused multiply-add rounds once and would change the results.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/bond_kernel_avx2.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx2;-ffp-contract=off")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/bond_kernel_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-ffp-contract=off")
  target_compile_definitions(icedem_dem PRIVATE ICEDEM_WIDE_LANES)
else()
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/bond_kernel_avx2.cpp
                              ${CMAKE_CURRENT_SOURCE_DIR}/bond_kernel_avx512.cpp PROPERTIES
                              HEADER_FILE_ONLY ON)
endif()
