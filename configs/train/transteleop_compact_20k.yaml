# The accuracy run of docs/results/compact_20k.md: the compact Transteleop (STN on) trained on the
# 20K-pair demo dataset (configs/dataset/demo_20k.yaml: 15,000 training pairs) for a fixed budget
# of 5 epochs (2,340 steps of 32, 75K pairs seen; about 30-40 minutes on this 2-core machine), with
# the learning rate quartered every 2 epochs (0.002, 0.0005, 0.000125). The budget is in steps, not
# minutes, so the result does not depend on the machine's load. Model and loss: the defaults of
# configs/train/transteleop_compact.yaml (docs/paper_facts.md §1-2).
#   transteleop train --config configs/train/transteleop_compact_20k.yaml --data out/dataset/demo_20k --out RUN
model:
  kind: transteleop
  variant: compact
optimizer:
  lr: 0.002
  step_epochs: 2           # lr x gamma every 2 epochs
  gamma: 0.25
train:
  epochs: 5
  batch_size: 32
  seed: 1
  threads: 0               # every core
  checkpoint_every_steps: 100
data:
  ram_budget_gb: 4
  augment: {depth_jitter: true, rotation: false}
