# Tiny parameters, an overlay on params.yaml (tests/conftest.py merges the two): every stage
# runs in seconds. 60 x 60 range images, 5 x 5 grids; the keys the tests rely on are pinned.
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
  stability_episodes: 3

scene_sweep:
  distance_max_m: [1.0, 1.6]
  n_episodes: 12
  seeds: [1]
  out_dir: data/scene_sweep

generalization:
  episodes_per_shape: 16
  workers: 1
  out_dir: data/generalization
  chunk_size: 8
  n_test_per_shape: 4
  n_relief: 6
  n_select: 6
  split_seeds: [1, 2]

reality:
  range_noise_std_m: 0.01
  dropout_share: 0.02
  pixel_dropout_share: 0.02
  tilt_std_deg: 0.5
  downscale: 2
sim_to_real:
  shapes: [box]
  distances_m: [0.6]
  bearings_deg: [0]
  office_distances_m: [0.6]
  office_bearings_deg: [0]
  repeats: 1
  record_placements: 1
  ablation_every: 1
  workers: 1

room:
  size_m: 2.5
  n_objects: 6
wandering:
  n_rooms: 2
  n_actions: 3
  economy_repeats: 1
  workers: 1

experience:
  n_rooms: 3
  steps_per_room: 4
  workers: 1
  out_dir: data/experience
  models_path: data/models_experienced/affordances.json

perception_study:
  n_episodes: 12
  noise_std_m: [0.0, 0.01]
  supports_m: [0.04]
  floor_draws: 1
  workers: 1
  out_dir: data/perception_study

missing_data:
  n_scenes: 6
  lost_shares: [0.02, 0.05]
  noise_std_m: 0.01
  sparse_share: 0.15
  row_step: 4
  camera_fov_deg: [87, 58]
  seed: 2007
  workers: 1

curiosity:
  seeds: [1, 2]
  bootstrap_sizes: [2]
  band_widths: [1.0, 3.0]
  n_features: 5
  retrain_every: 1
  refresh_every: 2
  budgets: [2, 4]
  live_scenes: 4
  live_bootstrap: 2

learning_while_wandering:
  rounds: 1
  rooms_per_round: 2
  steps_per_room: 3
  one_outcome_steps: 12
  relearn_every: 6
  final_rooms: 3
  workers: 1
  models_path: data/learning_while_wandering/affordances.json
