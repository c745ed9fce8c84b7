#include "dataset/retarget_seeds.h"

#include "dataset/pose_sampler.h"
#include "render/human_hand_skinning.h"

namespace transteleop {

std::vector<Eigen::VectorXd> prototype_seed_configurations(Retargeter* retargeter,
                                                           const HumanHandModel& human_model) {
  const Eigen::VectorXd q_neutral = retargeter->reference().q_neutral;
  std::vector<Eigen::VectorXd> found;  // solutions so far: later prototypes may start from them
  HumanKeypoints keypoints;
  for (int p = 0; p < static_cast<int>(pose_prototypes().size()); ++p) {
    pose_human_hand_keypoints(human_model, prototype_pose(p), &keypoints);
    RetargetResult best = retargeter->retarget_from(keypoints, q_neutral);
    for (const Eigen::VectorXd& q : found) {
      RetargetResult other = retargeter->retarget_from(keypoints, q);
      if (other.cost < best.cost) best = std::move(other);
    }
    found.push_back(best.q);
  }
  found.push_back(q_neutral);
  return found;
}

}  // namespace transteleop
