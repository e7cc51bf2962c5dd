// The processes of one job started by mpirun (OpenMPI), or this process alone. MPI lives in the
// module dc3dcd-mpi.so (built only when CMake finds MPI; the .deb and the studio do without it),
// loaded on the first call to world() and only under mpirun: without mpirun, or with one rank,
// nothing is loaded and every result is today's, a group of one.
#pragma once

#include <cstddef>

namespace dc3dcd {

// What data-parallel code needs of its group of processes: who it is, and sums over all of them.
// ProcessGroup is MPI's (or this process alone); the tests make groups of threads.
class Collectives {
 public:
  virtual ~Collectives() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // In place: every member's `values` become the element-wise sum over the members. Every
  // member calls it with the same n, in the same order of calls.
  virtual void allreduceSum(double* values, std::size_t n) = 0;
  virtual void allreduceSum(float* values, std::size_t n) = 0;
};

class ProcessGroup final : public Collectives {
 public:
  // The job's processes. Under mpirun with several ranks, loads the module and starts MPI (once;
  // finalised at exit). Throws Error when mpirun started several ranks and the module is absent
  // or fails.
  static ProcessGroup& world();

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  // In place: every rank's `values` become the element-wise sum over the ranks (a no-op alone).
  void allreduceSum(double* values, std::size_t n) override;
  void allreduceSum(float* values, std::size_t n) override;  // gradients: half the bytes of doubles
  void barrier();

  // After an error on one rank of several: MPI_Abort, so that the others, waiting in a
  // collective, end too instead of hanging (mpirun then ends the job with `code`). Returns when
  // MPI was never started (one process).
  static void abortJob(int code);

  // Ranks mpirun announced in the environment (OpenMPI, PMIx or PMI); 1 when not under mpirun.
  static int launchedRanks();

 private:
  ProcessGroup() = default;
  int rank_ = 0, size_ = 1;
};

}  // namespace dc3dcd
