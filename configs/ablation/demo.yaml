# The demo ablation (docs/evaluation.md): the paper's comparison at a scale a 2-core machine
# finishes in about 100 minutes. Every run trains 2 epochs of the 15,000 training pairs of the
# 20K demo dataset with seed 1, the learning rate quartered after the first epoch, and is scored
# on its 2,500 test pairs and on two shifted test sets of 1,000 pairs each.
#   transteleop ablate --config configs/ablation/demo.yaml --out out/ablation/demo
dataset: ../dataset/demo_20k.yaml
epochs: 2
seed: 1
threads: 0
common_overrides:
  optimizer: {step_epochs: 1, gamma: 0.25}
  train: {batch_size: 32, checkpoint_every_steps: 100}
  data: {ram_budget_gb: 4}
runs:
  - {name: transteleop, config: ../train/transteleop_compact.yaml}
  - {name: nostn, config: ../train/transteleop_nostn.yaml}
  - {name: ganteleop, config: ../train/ganteleop.yaml}
  - {name: teachnet, config: ../train/teachnet.yaml}
  - {name: robotonly, config: ../train/robotonly.yaml}
  # Our finding: the joint loss on radians instead of the release's normalised units.
  - name: transteleop_radians
    config: ../train/transteleop_compact.yaml
    overrides: {model: {joint_output: radians}}
  # A second training seed of Transteleop, so the STN's difference can be set against the
  # difference between two seeds of one model.
  - name: transteleop_seed2
    config: ../train/transteleop_compact.yaml
    overrides: {train: {seed: 2}}
generalisation:
  - {name: small_hands, dataset: ../dataset/shifted_small_hands.yaml}
  - {name: large_hands, dataset: ../dataset/shifted_large_hands.yaml}
evaluate: {split: test, gallery: 4}
