// Warm-start seeds for the retargeting: the robot configurations of the sampler's prototypes.
// Each prototype hand (pose_sampler.h, no noise) is posed on the human hand model, its keypoints
// are retargeted from several starts (the neutral configuration and the configurations already
// found), and the best solution becomes that prototype's seed. A retarget then starts from the
// seed nearest its goals (WarmStart::kNearestSeed), which is close to the answer for most
// sampled poses, so the solver needs few iterations and rarely ends in a poor local minimum.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "dataset/retargeter.h"
#include "render/human_hand_model.h"

namespace transteleop {

// (n_dof) per prototype, pose_prototypes() order, followed by the neutral configuration.
// Deterministic. Uses *retargeter (its seeds are not changed; its stats are).
std::vector<Eigen::VectorXd> prototype_seed_configurations(Retargeter* retargeter,
                                                           const HumanHandModel& human_model);

}  // namespace transteleop
