# safeland sweep configs/sweeps/leave-one-family-out.yaml --out runs/lofo
# Leave each of four families out of training in turn (two seeds each), evaluate on held-out
# seeds of all four: the table's "left-out family" column is the success on the family the
# arm never saw. A long study: hand it to a cluster with --address.
name: leave-one-family-out
train:
  preset: fast
  scenes: meadow:0-79,urban:0-79,construction:0-79,glacier:0-79
  total_steps: 5000000
axes:
  leave_out: [meadow, urban, construction, glacier]
  seed: 2
evaluate:
  episodes: 200
  scenes: meadow:1000-1049,urban:1000-1049,construction:1000-1049,glacier:1000-1049
  held_out: true      # refuse evaluation scenes a trial trained on (--train-scenes)
resources:
  threads: 2
