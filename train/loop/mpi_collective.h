// Collective over MPI (OpenMPI): one process per rank, MPI_COMM_WORLD.
//
// `transteleop train` started by mpirun (or srun) finds the launcher's environment
// (OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_RANK) and creates an MpiCollective; started directly it
// runs as one process without touching MPI. docs/training.md shows how to run on a cluster.
#pragma once

#include <memory>

#include "nn/collective.h"

namespace transteleop {

// True when this process was started by an MPI launcher.
bool launched_by_mpi();

class MpiCollective : public Collective {
 public:
  // MPI_Init (once per process); MPI_Finalize in the destructor.
  MpiCollective();
  ~MpiCollective() override;
  MpiCollective(const MpiCollective&) = delete;
  MpiCollective& operator=(const MpiCollective&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void allreduce_sum(double* data, int64_t n) override;
  void allreduce_sum(float* data, int64_t n) override;
  void broadcast(void* data, int64_t bytes) override;
  // Ends the process of every rank with `exit_code` (MPI_Abort): for an error on one rank, which
  // the others would otherwise wait for forever in their next collective.
  [[noreturn]] void abort_all_ranks(int exit_code);

 private:
  int rank_ = 0, size_ = 1;
};

}  // namespace transteleop
