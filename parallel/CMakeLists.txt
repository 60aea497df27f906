# How icedem runs work in parallel.
# icedem_parallel, every build: the thread pool and the launcher's environment.
add_library(icedem_parallel STATIC thread_pool.cpp launcher.cpp)
target_include_directories(icedem_parallel PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icedem_parallel PUBLIC Threads::Threads)
# icedem_mpi, with ICEDEM_MPI only: the task farm over MPI ranks (session, start-up agreement,
# rank 0's scheduler, the worker ranks' loop). It knows nothing of what it runs; the sweep
# (study/sweep_mpi) and the forward runs of calibrate / invert (calibrate/dem/forward_mpi) put their
# tasks on it. Defines ICEDEM_HAVE_MPI for whatever links it.
if(ICEDEM_MPI)
  add_library(icedem_mpi STATIC mpi_farm.cpp)
  target_link_libraries(icedem_mpi PUBLIC icedem_parallel MPI::MPI_C)
  target_compile_definitions(icedem_mpi PUBLIC ICEDEM_HAVE_MPI=1)
endif()
