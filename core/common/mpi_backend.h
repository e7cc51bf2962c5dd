// The seam between the engine (common/process_group.h) and MPI, which lives in the module
// dc3dcd-mpi.so (core/common/mpi/): plain C functions, 0 on success, an MPI error code otherwise;
// nothing else crosses.
#pragma once

namespace dc3dcd::mpi {

inline constexpr const char* kModuleFile = "dc3dcd-mpi.so";
inline constexpr const char* kInit = "dc3dcd_mpi_init";            // int (int* rank, int* size)
inline constexpr const char* kAllreduce = "dc3dcd_mpi_allreduce_sum";  // int (double* values, long long n)
inline constexpr const char* kAllreduceFloat = "dc3dcd_mpi_allreduce_sum_float";  // int (float*, long long)
inline constexpr const char* kAbort = "dc3dcd_mpi_abort";          // int (int code)
inline constexpr const char* kBarrier = "dc3dcd_mpi_barrier";      // int ()
inline constexpr const char* kFinalize = "dc3dcd_mpi_finalize";    // int ()

using InitFn = int (*)(int*, int*);
using AllreduceFn = int (*)(double*, long long);
using AllreduceFloatFn = int (*)(float*, long long);
using AbortFn = int (*)(int);
using BarrierFn = int (*)();
using FinalizeFn = int (*)();

}  // namespace dc3dcd::mpi
