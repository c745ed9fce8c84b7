# Transteleop, compact variant (ours, for CPU training; docs/paper_facts.md §1), STN on.
# Every key of the model, loss and optimizer sections is listed with its default
# (train/model/model_config.h reads them; unknown keys are rejected).
model:
  kind: transteleop        # transteleop | robotonly | teachnet | ganteleop
  variant: compact         # compact | paper: the presets of the widths below
  stn: true                # the spatial transformer before the encoder
  stn_identity_init: true  # its last FC starts at the identity transform (the release does not)
  base_channels: 32        # encoder stem width; the encoder ends at 16x (512 channels, 6x6)
  residual_blocks: 3       # the release (the paper says 2)
  dropout: 0.5             # inside each residual block
  pose_width: 512          # Z_pose (paper: 8192)
  zr_width: 512            # Z_R (paper: 18432 = 512x6x6, read directly by the decoder)
  joint_hidden: [512, 128] # joint module hidden widths, BN + ReLU each (paper: [8192, 128])
  joint_output: normalized # normalized: theta = out*(upper-lower)+lower, MSE on normalised
                           # values (the release); radians: theta = out, MSE in rad
loss:
  recon_weight: 1          # lambda_recon (docs/paper_facts.md §2)
  joint_weight: 10         # lambda_joint
  recon_norm: l2           # l2 (paper) | l1 (release)
optimizer:
  type: adam               # adam (lr, betas, eps, weight_decay) | sgd (lr, momentum, weight_decay)
  lr: 0.002
  betas: [0.5, 0.999]
  eps: 1.0e-8
  weight_decay: 0
  step_epochs: 30          # lr x gamma every step_epochs epochs
  gamma: 0.1
