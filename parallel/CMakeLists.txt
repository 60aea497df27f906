# MPI: the task farm (session, start-up agreement, rank 0's scheduler, the worker ranks' loop,
# the wire helpers). It knows nothing of what it runs; the sweep (study/sweep_mpi) and the forward
# runs of calibrate / invert (calibrate/forward_mpi) put their tasks on it.
# Built only with ICEDEM_MPI; defines ICEDEM_HAVE_MPI for whatever links it.
if(ICEDEM_MPI)
  add_library(icedem_mpi STATIC mpi_farm.cpp)
  target_include_directories(icedem_mpi PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(icedem_mpi PUBLIC MPI::MPI_C Threads::Threads)
  target_compile_definitions(icedem_mpi PUBLIC ICEDEM_HAVE_MPI=1)
endif()
