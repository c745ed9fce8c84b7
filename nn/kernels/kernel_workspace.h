// One thread's kernel state: the oneDNN convolution primitives and their buffers, the bf16 GEMM
// primitives and conversion buffers, the Winograd transforms' buffers. Everything is made at
// first use and grows only, so a steady-state call creates and allocates nothing; its owner
// (ExecContext, one per pool thread) keeps it, so an inference engine warms it with one forward
// at load and no kernel hides per-thread state of its own.
#pragma once

#include "nn/kernels/conv_primitive.h"
#include "nn/kernels/gemm.h"
#include "nn/kernels/winograd.h"

namespace transteleop {

struct KernelWorkspace {
  ConvPrimitiveWorkspace conv_primitives;
  GemmBf16Workspace gemm_bf16;
  WinogradWorkspace winograd;
};

}  // namespace transteleop
