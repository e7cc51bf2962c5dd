// dc3dcd-mpi.so: the MPI calls the engine makes (common/mpi_backend.h), on MPI_COMM_WORLD.
// The C API only: OpenMPI and MPICH pull in their C++ bindings (another library) otherwise.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <climits>

namespace {

template <typename T>
int allreduceSum(T* values, long long n, MPI_Datatype type) {
  for (long long done = 0; done < n;) {  // MPI counts are int
    const int count = int(n - done < INT_MAX ? n - done : INT_MAX);
    if (const int rc = MPI_Allreduce(MPI_IN_PLACE, values + done, count, type, MPI_SUM, MPI_COMM_WORLD); rc != MPI_SUCCESS)
      return rc;
    done += count;
  }
  return MPI_SUCCESS;
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) int dc3dcd_mpi_init(int* rank, int* size) {
  int started = 0;
  MPI_Initialized(&started);
  if (!started) {
    int provided = 0;
    if (const int rc = MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided); rc != MPI_SUCCESS) return rc;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, rank);
  return MPI_Comm_size(MPI_COMM_WORLD, size);
}

__attribute__((visibility("default"))) int dc3dcd_mpi_allreduce_sum(double* values, long long n) {
  return allreduceSum(values, n, MPI_DOUBLE);
}

__attribute__((visibility("default"))) int dc3dcd_mpi_allreduce_sum_float(float* values, long long n) {
  return allreduceSum(values, n, MPI_FLOAT);
}

__attribute__((visibility("default"))) int dc3dcd_mpi_abort(int code) { return MPI_Abort(MPI_COMM_WORLD, code); }

__attribute__((visibility("default"))) int dc3dcd_mpi_barrier() { return MPI_Barrier(MPI_COMM_WORLD); }

__attribute__((visibility("default"))) int dc3dcd_mpi_finalize() {
  int finished = 0;
  MPI_Finalized(&finished);
  return finished ? MPI_SUCCESS : MPI_Finalize();
}

}  // extern "C"
