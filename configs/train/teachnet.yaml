# TeachNet (docs/paper_facts.md §1 baselines): two unshared branches (human, robot), each a stem, three
# stages and an FC head to a 128-d embedding and the 22 joints. Input 96 here (100 in the
# release): the stages end at 512 x 3 x 3 (nn/net/teachnet_branch.h).
model:
  kind: teachnet
  stem_channels: 64
  stage_channels: [128, 256, 512]
  fc_widths: [512, 256, 128]   # BN + ReLU each; the last is the embedding
  joint_output: radians        # the release regresses rad directly; normalized also works
loss:                          # all weights 1 (docs/paper_facts.md §1)
  robot_weight: 1              # MSE(robot branch joints)
  human_weight: 1              # MSE(human branch joints)
  consistency_weight: 1        # MSE(e_h, stop_grad(e_r))
  joint_limit_weight: 1        # hinge outside the release limits, both branches
optimizer:
  type: adam
  lr: 0.002
  betas: [0.5, 0.999]
  step_epochs: 30
  gamma: 0.1
