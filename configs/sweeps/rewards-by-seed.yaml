# safeland sweep configs/sweeps/rewards-by-seed.yaml --out runs/rewards-by-seed
# Two reward presets x three seeds of the fast preset on the checkerboard, each evaluated on
# the 50 episodes of `safeland evaluate --seed 0`: 6 trials, 2 arms in the table.
name: rewards-by-seed
train:
  preset: fast
  scenes: checkerboard
axes:
  reward: [fast, early-termination]
  seed: [0, 1, 2]
evaluate:
  episodes: 50
  seed: 0
resources:
  threads: 1          # 1 torch + 1 numba thread per trial: 2 trials at once on 2 cores
  max_failures: 3
