// The solver's parameter vector x and the joint vector q it stands for.
//
// x holds the free coordinates of q (every dof except the mapping's fixed joints); the fixed
// ones come from a template. For Ceres, x is cut into parameter blocks: one block of 2 for each
// coupling (q_lo, q_hi), one block of 1 for every other coordinate. Holding a coordinate on its
// bound is then SetParameterBlockConstant, and only the coupled pairs ever need a Manifold
// (retarget_solver.h), which keeps Ceres' per-evaluation work small. x is stored block after
// block: "slot" i is position i of that storage.
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "dataset/hand_mapping.h"
#include "render/robot_model.h"

namespace transteleop {

class RetargetParameters {
 public:
  // `q_template` (n_dof) gives the values of the fixed coordinates.
  RetargetParameters(const RobotModel& model, const HandMapping& mapping,
                     const Eigen::VectorXd& q_template);

  int num_x() const { return static_cast<int>(slot_dofs_.size()); }
  int num_dofs() const { return static_cast<int>(q_template_.size()); }

  struct Block {
    int offset = 0;  // first slot
    int size = 1;    // 1, or 2 for a coupling (q_lo at offset, q_hi at offset + 1)
  };
  const std::vector<Block>& blocks() const { return blocks_; }
  std::vector<int> block_sizes() const;
  // Pointers to each block inside a contiguous x (num_x), for Problem::AddResidualBlock.
  std::vector<double*> block_pointers(double* x) const;

  // x (num_x) -> q (n_dof), the fixed coordinates from the template.
  void q_from_x(const double* x, Eigen::VectorXd* q) const;
  Eigen::VectorXd q_from_x(const double* x) const;
  // q -> x, clamped into the bounds.
  void x_from_q(const Eigen::VectorXd& q, double* x) const;
  // Ceres' per-block parameter pointers -> contiguous x (num_x).
  void gather(double const* const* parameters, double* x) const;

  // Box bounds per slot: the mapping's limits.
  const Eigen::VectorXd& lower_x() const { return lower_x_; }
  const Eigen::VectorXd& upper_x() const { return upper_x_; }
  // The couplings as (slot of q_lo, slot of q_hi): x[first] <= x[second].
  const std::vector<std::pair<int, int>>& coupled_slots() const { return coupled_slots_; }
  // The q index of each slot.
  const std::vector<int>& slot_dofs() const { return slot_dofs_; }
  // The slot of a q index, -1 for a fixed one.
  int slot_of_dof(int dof) const { return slot_of_dof_[dof]; }

  // Zeroes Ceres' per-block Jacobians (rows, block size), row-major, skipping the null ones
  // (constant blocks).
  void zero_jacobians(int rows, double** jacobians) const;
  // The slots that move `link`: the free coordinates of the joints from the link up to the root,
  // ascending. A point or direction fixed on the link has derivatives in these columns only.
  std::vector<int> slots_moving(const RobotModel& model, int link) const;
  // Adds scale * J_q(:, slot columns) into rows [row, row + J_q.rows()) of Ceres' per-block
  // Jacobians, for the given slots (every other column of J_q must be zero: the terms pass
  // slots_moving of their links). J_q: (rows, n_dof), derivatives with respect to q (dq/dx is a
  // column selection).
  template <typename Derived>
  void add_free_columns(const Eigen::MatrixBase<Derived>& J_q, double scale, int row,
                        const std::vector<int>& slots, double** jacobians) const {
    for (int i : slots) {
      const SlotPlace& p = slot_place_[i];
      double* J = jacobians[p.block];
      if (!J) continue;
      for (int r = 0; r < J_q.rows(); ++r)
        J[(row + r) * p.size + p.column] += scale * J_q(r, slot_dofs_[i]);
    }
  }

 private:
  Eigen::VectorXd q_template_;  // (n_dof)
  std::vector<int> slot_dofs_;  // (num_x)
  std::vector<int> slot_of_dof_;  // (n_dof)
  std::vector<Block> blocks_;
  struct SlotPlace {
    int block, size, column;  // the slot is column `column` of block `block` (of `size`)
  };
  std::vector<SlotPlace> slot_place_;  // (num_x)
  Eigen::VectorXd lower_x_, upper_x_;
  std::vector<std::pair<int, int>> coupled_slots_;
};

}  // namespace transteleop
