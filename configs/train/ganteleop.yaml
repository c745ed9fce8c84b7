# GANteleop (docs/paper_facts.md §1 baselines): the compact Transteleop generator plus the release's
# PatchGAN discriminator, pix2pix alternating updates (train/model/ganteleop_model.h).
# Structure keys of the generator: transteleop_compact.yaml.
model:
  kind: ganteleop
  variant: compact
  stn: true
  joint_output: normalized
  discriminator:
    channels: 32         # ndf (the release)
    layers: 2            # pix2pix n_layers (the release): a 22x22 logit map for 96 input
    conditional: false   # false: D sees the robot image only (the release's 1-channel D);
                         # true: D sees (human, robot) stacked (conditional pix2pix)
loss:
  recon_weight: 150      # lambda_L1 (the release)
  recon_norm: l1         # the release's GAN uses L1; l2 = the paper's weighted L2
  joint_weight: 10       # lambda_joint, as Transteleop
  gan_weight: 1          # lambda_GAN
  discriminator_weight: 0.5   # D loss = 0.5 (BCE real + BCE fake), pix2pix
optimizer:               # the generator's; the release: Adam lr 2e-4, betas (0.5, 0.999)
  type: adam
  lr: 0.0002
  betas: [0.5, 0.999]
  step_epochs: 30
  gamma: 0.1
  discriminator:         # the discriminator's (defaults: the generator's settings)
    type: adam
    lr: 0.0002
    betas: [0.5, 0.999]
