# MPI: distributed sweeps (rank 0 schedules and writes the table, the other ranks run
# simulations) and the forward runs of calibrate / invert over ranks (mpi_forward).
# Built only with ICEDEM_MPI; defines ICEDEM_HAVE_MPI for whatever links it (the icedem command).
add_library(icedem_mpi STATIC mpi_common.cpp mpi_sweep.cpp mpi_forward.cpp)
target_include_directories(icedem_mpi PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(icedem_mpi PUBLIC icedem_calibrate MPI::MPI_C Threads::Threads)
target_compile_definitions(icedem_mpi PUBLIC ICEDEM_HAVE_MPI=1)
