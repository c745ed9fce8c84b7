# The README's main job (scripts/demo.sh): the compact Transteleop (STN on, docs/paper_facts.md §1)
# trained for a few minutes on the demo shards. Model, loss and optimizer: the defaults of
# configs/train/transteleop_compact.yaml. Continue it with `transteleop train ... --resume`
# after raising max_minutes (or setting it to 0).
model:
  kind: transteleop
  variant: compact
train:
  epochs: 150
  batch_size: 32
  seed: 1
  threads: 0               # every core
  max_minutes: 5           # stop (with a checkpoint) after 5 minutes
  checkpoint_every_steps: 100
data:
  ram_budget_gb: 4
  augment: {depth_jitter: true, rotation: false}
