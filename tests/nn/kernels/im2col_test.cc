#include "nn/kernels/im2col.h"

#include <gtest/gtest.h>

#include <vector>

#include "core/rng.h"

namespace transteleop {
namespace {

// The lowering straight from its definition (im2col.h): col[(c, i, j)][(oh, ow)] =
// x[c][oh*s - p + i][ow*s - p + j], 0 outside the image.
float lowered(const ConvGeometry& g, const std::vector<float>& x, int c, int i, int j, int oh, int ow) {
  const int h = oh * g.stride - g.pad + i, w = ow * g.stride - g.pad + j;
  if (h < 0 || h >= g.height || w < 0 || w >= g.width) return 0.f;
  return x[(int64_t(c) * g.height + h) * g.width + w];
}

// Every row width from 1 to 70 (the vector blocks of the stride-2 rows, their last block taken
// from the odd lanes, the scalar remainders), kernels 1 to 5, every pad below the kernel: the
// lowering must equal the definition exactly, and col2im must add each entry to its pixel in
// the same order as one scalar pass over the entries (so exactly the same sums).
TEST(Im2colTest, StridedRowsMatchTheDefinitionExactly) {
  Rng rng(5);
  int vector_rows = 0;
  for (int stride : {1, 2, 3})
    for (int k = 1; k <= 5; ++k)
      for (int pad = 0; pad < k; ++pad)
        for (int width = 1; width <= 70; ++width) {
          const int height = 4;
          const int oh = (height + 2 * pad - k) / stride + 1, ow = (width + 2 * pad - k) / stride + 1;
          if (oh <= 0 || ow <= 0) continue;
          const ConvGeometry g{2, height, width, k, stride, pad, oh, ow};
          std::vector<float> x(size_t(2) * height * width);
          for (float& v : x) v = float(rng.uniform(-1, 1));
          const int64_t ld = g.cols() + 3;  // a row stride wider than a row
          std::vector<float> col(size_t(g.rows()) * ld, 7.f);
          im2col(g, x.data(), col.data(), ld);
          for (int c = 0; c < 2; ++c)
            for (int i = 0; i < k; ++i)
              for (int j = 0; j < k; ++j) {
                const float* row = col.data() + ((int64_t(c) * k + i) * k + j) * ld;
                for (int r = 0; r < oh; ++r)
                  for (int q = 0; q < ow; ++q)
                    ASSERT_EQ(row[r * ow + q], lowered(g, x, c, i, j, r, q))
                        << "stride " << stride << " k " << k << " pad " << pad << " width " << width;
              }
          if (stride == 2 && ow >= 8) ++vector_rows;

          for (float& v : col) v = float(rng.uniform(-1, 1));
          std::vector<float> dx(x.size()), expect(x.size());
          for (float& v : dx) v = float(rng.uniform(-1, 1));
          expect = dx;
          for (int c = 0; c < 2; ++c)
            for (int i = 0; i < k; ++i)
              for (int j = 0; j < k; ++j)
                for (int r = 0; r < oh; ++r)
                  for (int q = 0; q < ow; ++q) {
                    const int h = r * stride - pad + i, w = q * stride - pad + j;
                    if (h < 0 || h >= height || w < 0 || w >= width) continue;
                    expect[(int64_t(c) * height + h) * width + w] += col[((int64_t(c) * k + i) * k + j) * ld + r * ow + q];
                  }
          col2im_add(g, col.data(), ld, dx.data());
          for (size_t e = 0; e < dx.size(); ++e)
            ASSERT_EQ(dx[e], expect[e]) << "stride " << stride << " k " << k << " pad " << pad << " width " << width
                                        << " value " << e;
        }
  EXPECT_GT(vector_rows, 100);
}

}  // namespace
}  // namespace transteleop
