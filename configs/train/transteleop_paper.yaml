# Transteleop, paper variant (the public release's widths, docs/paper_facts.md §1: about 472M
# parameters), STN on. Keys: configs/train/transteleop_compact.yaml.
model:
  kind: transteleop
  variant: paper           # pose_width 8192, zr_width 18432, joint_hidden [8192, 128]
  stn: true
  residual_blocks: 3
  dropout: 0.5
  joint_output: normalized
loss:
  recon_weight: 1
  joint_weight: 10
  recon_norm: l2
optimizer:
  type: adam
  lr: 0.002
  betas: [0.5, 0.999]
  step_epochs: 30
  gamma: 0.1
