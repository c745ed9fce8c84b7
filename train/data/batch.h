// One training batch as the loader hands it to a model: the local part of a global batch (with
// MPI, each rank holds global_batch / ranks consecutive samples of it).
#pragma once

#include <cstdint>
#include <vector>

#include "nn/tensor.h"

namespace transteleop {

struct Batch {
  Tensor human;   // (N, 1, 96, 96) human depth crops in [-1, 1], background +1, augmented
  Tensor robot;   // (N, 1, 96, 96) robot depth crops in [-1, 1], background +1
  Tensor alpha;   // (N, 1, 96, 96) reconstruction-loss weights in [0, 1] (docs/paper_facts.md §2)
  Tensor joints;  // (N, 22) target robot joints, rad, docs/paper_facts.md §3 order
  // Position of each local sample in the dataset (the loader's global sample index).
  std::vector<int64_t> sample_index;
  // Index, within the global batch, of local sample 0; and the global batch's size. Randomness
  // that is per sample (dropout masks, augmentation) is drawn from (seed, global position) so
  // that the result does not depend on how many ranks share the batch.
  int64_t global_offset = 0;
  int64_t global_size = 0;
  int64_t size() const { return human.rank() ? human.dim(0) : 0; }
};

}  // namespace transteleop
