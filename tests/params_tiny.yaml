# Tiny parameters: every stage runs in seconds. 60 x 60 range images, 5 x 5 grids.
scanner:
  rows: 60
  cols: 60
features:
  grid_px: 12
  bins: 18
scenes:
  n_objects: 4
episodes:
  n_episodes: 12
  seed: 7
  workers: 1
  out_dir: data/episodes
  chunk_size: 4
learning:
  n_test: 4
  n_relief: 4
  relieff_neighbors: 1
  candidate_counts: [1, 2, 5]
  spread_seeds: [1, 2]
  curve_sizes: [4, 8]
  models_path: data/models/affordances.json
room:
  size_m: 2.5
  n_objects: 6
wandering:
  n_rooms: 2
  n_actions: 3
  economy_repeats: 1
