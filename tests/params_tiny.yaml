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
  n_episodes: 6
  seed: 7
  workers: 1
  out_dir: data/episodes
  chunk_size: 2
