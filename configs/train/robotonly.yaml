# Robotonly (docs/paper_facts.md §1 baselines): the compact encoder, embedding and joint module on the
# robot images (the fixed frontal view), no decoder, no STN. Keys: transteleop_compact.yaml
# (the decoder has no keys here; the loss is lambda_joint * MSE only).
model:
  kind: robotonly
  variant: compact
  stn: false
  residual_blocks: 3
  dropout: 0.5
  pose_width: 512
  zr_width: 512
  joint_hidden: [512, 128]
  joint_output: normalized
loss:
  joint_weight: 10
optimizer:
  type: adam
  lr: 0.002
  betas: [0.5, 0.999]
  step_epochs: 30
  gamma: 0.1
