# The processes of one run (docs/cluster.md): rank and size, the deterministic assignment of work,
# and the collection of serialised results in a fixed order, over MPI when INTERPLAY_MPI is on and
# the program is started by mpirun/srun, else as one process. Only the interplay program links it:
# the engine, libinterplay and the Python module know nothing of MPI.
if(INTERPLAY_MPI)
  set(_cluster_backend src/cluster_mpi.cpp)
  set(_cluster_mpi MPI::MPI_CXX)
else()
  set(_cluster_backend src/cluster_single.cpp)
  set(_cluster_mpi)
endif()
interplay_module(cluster
  SOURCES
    src/assign.cpp
    ${_cluster_backend}
  USES core
  PRIVATE ${_cluster_mpi})
target_compile_definitions(interplay_cluster PUBLIC INTERPLAY_HAS_MPI=$<BOOL:${INTERPLAY_MPI}>)
