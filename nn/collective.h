// The other processes of a data-parallel run, as the layers and the training loop need them:
// sums over every rank. A single process has no Collective (ExecContext::collective is null);
// train/loop/mpi_collective.h implements it with MPI.
#pragma once

#include <cstdint>

namespace transteleop {

class Collective {
 public:
  virtual ~Collective() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // In place: data[i] <- sum over ranks of data[i]. Every rank calls it with the same n, in the
  // same order (the layers run in the same order on every rank).
  virtual void allreduce_sum(double* data, int64_t n) = 0;
  virtual void allreduce_sum(float* data, int64_t n) = 0;
  // In place: rank 0's bytes to every rank.
  virtual void broadcast(void* data, int64_t bytes) = 0;
};

}  // namespace transteleop
