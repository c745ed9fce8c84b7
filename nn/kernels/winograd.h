// Winograd convolution F(m x m, 3x3), m = 2 or 3 (3x3 kernel, stride 1, zero padding), fp32, for
// CPUs where oneDNN 2.6 has no Winograd kernels (it has them for AVX-512 only). With alpha =
// m + 2, each m x m output tile costs alpha^2 products per channel pair instead of 9 m^2: 16
// instead of 36 for m = 2, 25 instead of 81 for m = 3. The products are P = alpha^2 matrix
// multiplications, one per transform coordinate xi, of the transformed input tiles V_xi (T, C),
// T = images x tiles, with the transformed weights U_xi (O, C), on the fp32 sgemm:
//   U = G g G^T (alpha x alpha per (o, c)), V = B^T d B (per (tile, c)), M_xi = V_xi U_xi^T,
//   Y = A^T M A (m x m per (tile, o)).
// The backward passes are the exact adjoints of these steps:
//   dM = A dY A^T,  dU_xi = dM_xi^T V_xi -> dW = G^T dU G,  dV_xi = dM_xi U_xi -> dx += B dV B^T.
// F(2, 3) interpolates at 0, 1, -1, inf (transforms hold +-1 and 1/2); F(3, 3) at 0, 1, -1, 2,
// inf (up to 4 in A and B, sixths in G), so it rounds a little more: both stay within a few ulps
// of the output scale. On the residual blocks' 6x6 maps F(3, 3) needs 100 products per channel
// pair and image against F(2, 3)'s 144 (4 tiles of 25 against 9 of 16).
//
// One pass runs as phases split over the pool by the caller, so that the products see the whole
// batch (T rows) and no thread keeps its own dU: the transforms split over images, the products
// over (coordinate, column block) items, the weight transforms over output channels. The
// full-batch arrays V (P, T, C), M (P, T, O) and dU (P, O, C) are the caller's; a WinogradWorkspace
// per calling thread (also the caller's: ExecContext::workspace) holds the rest, grow-only, so
// steady-state calls do not allocate.
#pragma once

#include <cstdint>
#include <vector>

namespace transteleop {

struct WinogradGeometry {
  int channels = 0, height = 0, width = 0;  // input image (C, H, W)
  int out_channels = 0, pad = 0;
  int m = 2;                                // output tile m x m, 2 or 3
  int alpha() const { return m + 2; }       // input tile alpha x alpha
  int points() const { return alpha() * alpha(); }  // P, the transform coordinates
  int out_height() const { return height + 2 * pad - 2; }
  int out_width() const { return width + 2 * pad - 2; }
  int tiles_h() const { return (out_height() + m - 1) / m; }
  int tiles_w() const { return (out_width() + m - 1) / m; }
  int64_t tiles() const { return int64_t(tiles_h()) * tiles_w(); }  // per image
  // The arrays' coordinate planes lie a cache line further apart than their size: the planes
  // of the residual blocks' arrays are powers of two (1 MB for U), so a tile's P rows, which
  // the transforms read or write together, would otherwise all map to the same cache sets.
  static constexpr int64_t kPlanePad = 16;
  int64_t u_plane() const { return int64_t(out_channels) * channels + kPlanePad; }  // U, dU: (O, C)
  int64_t v_plane(int n) const { return n * tiles() * channels + kPlanePad; }      // V: (T, C)
  int64_t m_plane(int n) const { return n * tiles() * out_channels + kPlanePad; }  // M: (T, O)
  int64_t weights_size() const { return points() * u_plane(); }  // U, dU
};

// One thread's buffers for the transforms and the backward products (grow-only).
struct WinogradWorkspace {
  std::vector<float> xt;    // this thread's images of x (or dx) channels-last, (n, H, W, C)
  std::vector<float> yt;    // of y (or dy), (n, OH, OW, O)
  std::vector<float> mt;    // one coordinate's dM transposed (O, T)
  std::vector<float> zero;  // a row of zeros (padding), and a row that absorbs dropped outputs
  std::vector<float> sink;
};

// The tile size with the fewer products for an out_h x out_w map (ties go to m = 2, which
// rounds less): 3 for 6x6 (100 against 144), 2 for 4x4 (64 against 100).
int winograd_tile_for(int out_h, int out_w);

// Sizes of the full-batch arrays for n images: V (P, T, C) and M (P, T, O), T = n * tiles, planes
// as above.
inline int64_t winograd_v_size(const WinogradGeometry& g, int n) { return g.points() * g.v_plane(n); }
inline int64_t winograd_m_size(const WinogradGeometry& g, int n) { return g.points() * g.m_plane(n); }

// U (P, O, C) from W (O, C, 3, 3), output channels [o0, o1).
void winograd_transform_weights(const WinogradGeometry& g, const float* W, float* U, int o0, int o1);

// dW (O, C, 3, 3) += G^T dU G, output channels [o0, o1).
void winograd_weight_grad(const WinogradGeometry& g, const float* dU, float* dW, int o0, int o1);

// The transforms, images [n0, n1) of a batch of n; x, y, dx, dy are the whole batch (NCHW); ws is
// the calling thread's.
// V = the input tiles of x, transformed.
void winograd_input_transform(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* x, float* V,
                              int n0, int n1);
// y (overwritten) = the output tiles of M, transformed back.
void winograd_output_transform(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* M, float* y,
                               int n0, int n1);
// dM = the output adjoint of dy.
void winograd_output_adjoint(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* dy, float* dM,
                             int n0, int n1);
// dx (overwritten) = the input adjoint of dV.
void winograd_input_adjoint(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* dV, float* dx,
                            int n0, int n1);

// The products are split into items (coordinate xi, column block): a coordinate's columns (O in
// the forward, C in the backward) split into enough blocks that the items divide evenly among
// `threads` (25 coordinates on 2 threads: 50 items of half a coordinate each).
int winograd_product_items(const WinogradGeometry& g, int threads);
// M_xi = V_xi U_xi^T for items [i0, i1) of winograd_product_items(g, threads).
void winograd_forward_products(const WinogradGeometry& g, int n, const float* V, const float* U, float* M,
                               int threads, int i0, int i1);
// dU_xi = dM_xi^T V_xi and, unless dV is null, dV_xi = dM_xi U_xi (both overwritten), for items
// [i0, i1). dV has V's layout.
void winograd_backward_products(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* V,
                                const float* dM, const float* U, float* dU, float* dV, int threads, int i0, int i1);

}  // namespace transteleop
