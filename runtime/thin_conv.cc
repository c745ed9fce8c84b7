#include "runtime/thin_conv.h"

namespace transteleop {

void thin_conv_forward(const float* x, int C, int H, int Wd, const float* W, const float* bias,
                       int k, int64_t o0, int64_t o1, float* y) {
  const int OH = H - k + 1, OW = Wd - k + 1;
  for (int64_t o = o0; o < o1; ++o) {
    const float* w_o = W + o * int64_t(C) * k * k;
    for (int r = 0; r < OH; ++r) {
      float* __restrict out = y + (o * OH + r) * int64_t(OW);
      for (int c = 0; c < OW; ++c) out[c] = bias[o];
      for (int ch = 0; ch < C; ++ch)
        for (int i = 0; i < k; ++i) {
          const float* __restrict in = x + (int64_t(ch) * H + r + i) * Wd;
          const float* w = w_o + (int64_t(ch) * k + i) * k;
          for (int j = 0; j < k; ++j) {
            const float wv = w[j];
            const float* __restrict src = in + j;
            for (int c = 0; c < OW; ++c) out[c] += wv * src[c];
          }
        }
    }
  }
}

}  // namespace transteleop
