#include "train/loop/mpi_collective.h"

// The C API only: OpenMPI's mpi.h otherwise pulls in the deprecated C++ bindings (libmpi_cxx).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <algorithm>
#include <cstdlib>

#include "core/error.h"

namespace transteleop {

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

MpiCollective::MpiCollective() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised && MPI_Init(nullptr, nullptr) != MPI_SUCCESS)
    throw Error("MPI_Init failed (is the process started by a working mpirun?)");
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiCollective::~MpiCollective() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (!finalised) MPI_Finalize();
}

// MPI counts are int: large buffers go in pieces of at most 2^30 elements.
template <typename T>
static void allreduce(T* data, int64_t n, MPI_Datatype type) {
  for (int64_t at = 0; at < n;) {
    const int count = int(std::min<int64_t>(n - at, int64_t(1) << 30));
    TT_CHECK(MPI_Allreduce(MPI_IN_PLACE, data + at, count, type, MPI_SUM, MPI_COMM_WORLD) == MPI_SUCCESS,
             "MPI_Allreduce failed");
    at += count;
  }
}

void MpiCollective::allreduce_sum(double* data, int64_t n) { allreduce(data, n, MPI_DOUBLE); }
void MpiCollective::allreduce_sum(float* data, int64_t n) { allreduce(data, n, MPI_FLOAT); }

void MpiCollective::broadcast(void* data, int64_t bytes) {
  char* p = static_cast<char*>(data);
  for (int64_t at = 0; at < bytes;) {
    const int count = int(std::min<int64_t>(bytes - at, int64_t(1) << 30));
    TT_CHECK(MPI_Bcast(p + at, count, MPI_BYTE, 0, MPI_COMM_WORLD) == MPI_SUCCESS, "MPI_Bcast failed");
    at += count;
  }
}

void MpiCollective::abort_all_ranks(int exit_code) {
  MPI_Abort(MPI_COMM_WORLD, exit_code);
  std::exit(exit_code);
}

}  // namespace transteleop
