# The full-size study (docs/evaluation.md): the paper's networks on the 400K-pair dataset, for
# bigger machines. Each run's training can also be started on its own under mpirun with the
# composed config that `ablate` writes to OUT/configs/<run>.yaml:
#   transteleop ablate --config configs/ablation/paper.yaml --out /shared/ablation
#   mpirun -np 8 transteleop train --config /shared/ablation/configs/transteleop.yaml \
#       --data /shared/ablation/data/main --out /shared/ablation/runs/transteleop
# (then rerun `ablate`: it resumes or skips the runs trained that way).
dataset: ../dataset/paper.yaml
epochs: 30
seed: 1
threads: 0
common_overrides:
  optimizer: {step_epochs: 10, gamma: 0.1}
  train: {batch_size: 32, checkpoint_every_steps: 1000}
  data: {ram_budget_gb: 16, shuffle_window_blocks: 16}
runs:
  - name: transteleop
    config: ../train/transteleop_paper.yaml
  - name: nostn
    config: ../train/transteleop_paper.yaml
    overrides: {model: {stn: false}}
  - name: ganteleop
    config: ../train/ganteleop.yaml
    overrides: {model: {variant: paper}}
  - {name: teachnet, config: ../train/teachnet.yaml}
  - name: robotonly
    config: ../train/robotonly.yaml
    overrides: {model: {variant: paper, pose_width: 8192, zr_width: 18432, joint_hidden: [8192, 128]}}
  - name: transteleop_radians
    config: ../train/transteleop_paper.yaml
    overrides: {model: {joint_output: radians}}
  - name: transteleop_seed2
    config: ../train/transteleop_paper.yaml
    overrides: {train: {seed: 2}}
generalisation:
  - {name: small_hands, dataset: ../dataset/shifted_small_hands.yaml}
  - {name: large_hands, dataset: ../dataset/shifted_large_hands.yaml}
evaluate: {split: test, gallery: 4}
