// The processes of one job started by mpirun (OpenMPI), or this process alone. MPI lives in the
// module dc3dcd-mpi.so (built only when CMake finds MPI; the .deb and the studio do without it),
// loaded on the first call to world() and only under mpirun: without mpirun, or with one rank,
// nothing is loaded and every result is today's, a group of one.
#pragma once

#include <cstddef>

namespace dc3dcd {

class ProcessGroup {
 public:
  // The job's processes. Under mpirun with several ranks, loads the module and starts MPI (once;
  // finalised at exit). Throws Error when mpirun started several ranks and the module is absent
  // or fails.
  static ProcessGroup& world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  // In place: every rank's `values` become the element-wise sum over the ranks (a no-op alone).
  void allreduceSum(double* values, std::size_t n);
  void barrier();

  // Ranks mpirun announced in the environment (OpenMPI, PMIx or PMI); 1 when not under mpirun.
  static int launchedRanks();

 private:
  ProcessGroup() = default;
  int rank_ = 0, size_ = 1;
};

}  // namespace dc3dcd
