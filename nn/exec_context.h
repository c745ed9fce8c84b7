// What a layer needs to run besides its inputs: the thread pool, the mode (train/eval), which
// kernels to use, per-thread scratch buffers shared by all layers and the kernels' per-thread
// state (all grow-only, so a steady-state step does not allocate).
#pragma once

#include <array>
#include <vector>

#include "core/thread_pool.h"
#include "nn/collective.h"
#include "nn/kernels/kernel_workspace.h"
#include "nn/tensor.h"

namespace transteleop {

struct ExecContext {
  explicit ExecContext(ThreadPool* pool_in)
      : pool(pool_in), scratch_(pool_in->num_threads()), workspaces_(pool_in->num_threads()) {}
  // The kernel state belongs to this context's threads: a copy would share or duplicate it.
  ExecContext(const ExecContext&) = delete;
  ExecContext& operator=(const ExecContext&) = delete;

  ThreadPool* pool;
  bool training = true;  // BatchNorm uses batch statistics, Dropout drops
  bool fast = true;      // float layers use the blocked-GEMM path; false = simple reference loops
  bool bf16 = false;     // fast path feeds bf16 inputs to the matrix products (fp32 accumulate)
  // The weights do not change between forwards (an inference engine): a layer converts its weights
  // into its kernels' layouts at its first forward only, instead of at every forward.
  bool frozen_weights = false;
  bool winograd = true;  // fp32 3x3 stride-1 convolutions (>= 16 channels) on Winograd kernels
  // The output tile of our Winograd kernels (nn/kernels/winograd.h): 0 = the one with the
  // fewer products for the map (winograd_tile_for), 2 or 3 = forced (benchmarks and tests).
  int winograd_tile = 0;
  // The backward passes of conv/deconv layers whose forward runs on oneDNN primitives: on the
  // primitives too, or on im2col + sgemm. kAuto takes conv_primitive_backward_preferred's choice
  // for this CPU; benchmarks and tests force one or the other.
  enum class ConvBackward { kAuto, kPrimitives, kGemm };
  ConvBackward conv_backward = ConvBackward::kAuto;

  // Data-parallel training: the ranks that share the global batch. BatchNorm's training-mode
  // statistics then span the global batch (synchronised BN), so a step gives the same result
  // whatever the rank count. Null in a single process.
  Collective* collective = nullptr;
  // Position, in the global batch, of this process's sample 0: per-sample randomness (dropout
  // masks) is drawn from the global position, not the local one.
  int64_t sample_offset = 0;

  // Scratch buffer `slot` of thread `thread`; contents are garbage between layer calls.
  static constexpr int kScratchSlots = 4;
  Tensor& scratch(int thread, int slot) { return scratch_[thread][slot]; }
  // Whole-batch scratch buffer `slot`, which all threads of one layer call share (e.g. the
  // Winograd path's transformed tiles); contents are garbage between layer calls.
  static constexpr int kSharedSlots = 3;
  Tensor& shared_scratch(int slot) { return shared_[slot]; }
  // The kernel state of pool thread `thread` (nn/kernels/kernel_workspace.h): the primitives
  // and buffers the kernels keep between calls. Thread 0 is the calling thread, which also runs
  // the calls made outside parallel loops.
  KernelWorkspace& workspace(int thread) { return workspaces_[thread]; }

 private:
  std::vector<std::array<Tensor, kScratchSlots>> scratch_;
  std::array<Tensor, kSharedSlots> shared_;
  std::vector<KernelWorkspace> workspaces_;
};

}  // namespace transteleop
