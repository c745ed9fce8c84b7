// Augmentation of the human depth crop (docs/paper_facts.md section 2; the robot crop, the joints and
// the alpha map are never augmented): an optional in-plane rotation, then a random depth offset
// of the foreground within its free range ("jitter").
//
// Crops are (96, 96) in [-1, 1] with background exactly +1 (render/hand_crop.h); foreground is
// every pixel < 1.
// - Rotation by angle a about the crop centre c = (47.5, 47.5) (pixel centres at integers):
//   out(p) = in(round(c + R(-a) (p - c))), background +1 where that falls outside the crop.
//   Nearest neighbour, not bilinear: interpolating would blend the hand's depth with the +1
//   background into depths that were never measured along the silhouette. In (u = column,
//   v = row) coordinates R(a) = [cos a, -sin a; sin a, cos a], so a positive angle turns the
//   content clockwise on screen. Angle 0 is the identity, bit for bit.
// - Jitter: with m, M the foreground's min and max, every foreground pixel gets + t with t
//   uniform in [-1 - m, 1 - M): the whole hand moves nearer or farther, staying in [-1, 1).
//
// Every random draw comes from one per-sample seed, augment_seed(seed, epoch, position), where
// position is the sample's place in the epoch order (global batch step * B + position in the
// global batch): the same sample gets the same augmentation on any rank count and after a resume.
#pragma once

#include <cstdint>

namespace transteleop {

struct AugmentOptions {
  bool depth_jitter = true;
  bool rotation = false;
  double rotation_range_deg = 180.0;  // angle uniform in [-range, range), range in [0, 180]
};

uint64_t augment_seed(uint64_t seed, int64_t epoch, int64_t position);

// The draws of one sample (whether or not the option using them is on).
struct AugmentDraw {
  double angle_rad = 0.0;   // in [-range, range)
  double jitter_unit = 0.0; // in [0, 1): where in the free range the offset lies
};
AugmentDraw augment_draw(const AugmentOptions& options, uint64_t sample_seed);

// human_out (96 * 96) = the augmented human_in (96 * 96); the two must not overlap. No heap use.
void augment_human(const float* human_in, const AugmentOptions& options, uint64_t sample_seed,
                   float* human_out);

// The two steps (used by augment_human; exposed for the tests).
void rotate_crop(const float* in, double angle_rad, float* out);  // in, out: (96 * 96), distinct
// Shifts the foreground of crop (96 * 96) in place by -1 - m + jitter_unit (2 - M + m); returns
// the offset (0 when there is no foreground).
float jitter_foreground(double jitter_unit, float* crop);

}  // namespace transteleop
