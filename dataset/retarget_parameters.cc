#include "dataset/retarget_parameters.h"

#include <algorithm>

#include "core/error.h"

namespace transteleop {

RetargetParameters::RetargetParameters(const RobotModel& model, const HandMapping& mapping,
                                       const Eigen::VectorXd& q_template)
    : q_template_(q_template) {
  TT_CHECK(q_template.size() == model.num_dofs(), "template has ", q_template.size(),
           " values, model has ", model.num_dofs());
  std::vector<bool> fixed(model.num_dofs(), false);
  for (const FixedJoint& f : mapping.fixed_joints) fixed[f.dof] = true;
  std::vector<int> partner(model.num_dofs(), -1);  // the other joint of a coupling
  std::vector<bool> is_lower(model.num_dofs(), false);
  for (const JointCoupling& c : mapping.couplings) {
    TT_CHECK(!fixed[c.lower_dof] && !fixed[c.upper_dof], "coupled joints must be free");
    partner[c.lower_dof] = c.upper_dof;
    partner[c.upper_dof] = c.lower_dof;
    is_lower[c.lower_dof] = true;
  }
  // Blocks in model order of their first joint; a coupling's block is (q_lo, q_hi).
  slot_of_dof_.assign(model.num_dofs(), -1);
  for (int d = 0; d < model.num_dofs(); ++d) {
    if (fixed[d] || slot_of_dof_[d] >= 0) continue;
    Block block;
    block.offset = static_cast<int>(slot_dofs_.size());
    if (partner[d] < 0) {
      slot_dofs_.push_back(d);
    } else {
      const int lo = is_lower[d] ? d : partner[d];
      const int hi = is_lower[d] ? partner[d] : d;
      slot_dofs_.push_back(lo);
      slot_dofs_.push_back(hi);
      block.size = 2;
      coupled_slots_.emplace_back(block.offset, block.offset + 1);
    }
    for (int j = 0; j < block.size; ++j) slot_of_dof_[slot_dofs_[block.offset + j]] = block.offset + j;
    blocks_.push_back(block);
  }
  TT_CHECK(!slot_dofs_.empty(), "the mapping fixes every joint");
  slot_place_.resize(slot_dofs_.size());
  for (size_t b = 0; b < blocks_.size(); ++b)
    for (int j = 0; j < blocks_[b].size; ++j)
      slot_place_[blocks_[b].offset + j] = {static_cast<int>(b), blocks_[b].size, j};
  lower_x_.resize(num_x());
  upper_x_.resize(num_x());
  for (int i = 0; i < num_x(); ++i) {
    lower_x_[i] = mapping.lower_limits[slot_dofs_[i]];
    upper_x_[i] = mapping.upper_limits[slot_dofs_[i]];
  }
}

std::vector<int> RetargetParameters::block_sizes() const {
  std::vector<int> sizes;
  for (const Block& b : blocks_) sizes.push_back(b.size);
  return sizes;
}

std::vector<double*> RetargetParameters::block_pointers(double* x) const {
  std::vector<double*> pointers;
  for (const Block& b : blocks_) pointers.push_back(x + b.offset);
  return pointers;
}

void RetargetParameters::q_from_x(const double* x, Eigen::VectorXd* q) const {
  *q = q_template_;
  for (int i = 0; i < num_x(); ++i) (*q)[slot_dofs_[i]] = x[i];
}

Eigen::VectorXd RetargetParameters::q_from_x(const double* x) const {
  Eigen::VectorXd q;
  q_from_x(x, &q);
  return q;
}

void RetargetParameters::x_from_q(const Eigen::VectorXd& q, double* x) const {
  TT_CHECK(q.size() == num_dofs(), "q has ", q.size(), " values, expected ", num_dofs());
  for (int i = 0; i < num_x(); ++i) x[i] = std::clamp(q[slot_dofs_[i]], lower_x_[i], upper_x_[i]);
}

void RetargetParameters::gather(double const* const* parameters, double* x) const {
  for (size_t b = 0; b < blocks_.size(); ++b)
    for (int j = 0; j < blocks_[b].size; ++j) x[blocks_[b].offset + j] = parameters[b][j];
}

std::vector<int> RetargetParameters::slots_moving(const RobotModel& model, int link) const {
  std::vector<int> slots;
  while (model.link(link).parent_joint >= 0) {
    const RobotJoint& joint = model.joint(model.link(link).parent_joint);
    if (joint.dof >= 0 && slot_of_dof_[joint.dof] >= 0) slots.push_back(slot_of_dof_[joint.dof]);
    link = joint.parent_link;
  }
  std::sort(slots.begin(), slots.end());
  slots.erase(std::unique(slots.begin(), slots.end()), slots.end());
  return slots;
}

void RetargetParameters::zero_jacobians(int rows, double** jacobians) const {
  for (size_t b = 0; b < blocks_.size(); ++b)
    if (jacobians[b]) std::fill(jacobians[b], jacobians[b] + rows * blocks_[b].size, 0.0);
}

}  // namespace transteleop
