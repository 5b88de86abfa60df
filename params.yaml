# traversa parameters: one section per concern (see traversa/config.py for every field's
# meaning). dvc.yaml stages depend on exactly the sections they use.

world:
  time_step_s: 0.005555555555555556   # 1/180 s
  solver_iterations: 10          # Bullet's default; pybullet's 50: 30% slower, 98 vs 97 of 210 runs afforded
  gravity_mps2: 9.81
  floor_friction: 1.0
  object_mass_kg: 12.0        # the same for every object, whatever its shape and size
  object_friction: 0.8
  object_rolling_friction: 0.0005
  settle_steps: 0             # objects are placed exactly at rest

robot:                        # Kurt3D: 45 x 33 x 47 cm, ~20 kg, differential drive
  length_m: 0.45
  width_m: 0.33
  height_m: 0.47
  body_height_m: 0.25
  ground_clearance_m: 0.03
  mass_kg: 20.0
  max_speed_mps: 0.9
  max_drive_force_n: 60.0
  max_lateral_force_n: 150.0
  max_drive_torque_nm: 15.0
  scanner_height_m: 0.42
  scanner_forward_m: 0.12

actions:
  headings_deg: [0, 20, -20, 40, -40, 60, -60]
  names: [forward, left_20, right_20, left_40, right_40, left_60, right_60]
  duration_s: 1.2
  displacement_m: 0.6
  success_fraction: 0.9

scanner:
  rows: 360
  cols: 360
  fan_deg: 180.0
  pitch_deg: 82.8
  max_range_m: 4.0
  supersample: 1              # 2: cast the paper's 720 x 720 and downscale to 360 x 360
  noise_std_m: 0.0

features:
  grid_px: 12
  bins: 18
  normals: plane              # least-squares plane over ~normal_support_m; central: 1-pixel differences (README)
  normal_support_m: 0.04      # window half-width at the pixel's range, seen face-on
  normal_max_px: 6            # the widest window: 13 x 13 pixels; a grid subset reads 7 px around
  depth_jump: 0.15            # neighbours on two surfaces: range step > 15% of the nearer range ...
  depth_jump_min_m: 0.06      # ... and > 6 cm (1 cm noise makes 1.4 cm steps)

scenes:
  n_objects: 10
  shapes: [box, sphere, cylinder_upright, cylinder_lying]
  size_min_m: 0.2
  size_max_m: 0.4
  distance_min_m: 0.25         # objects as close as gap_m to the bumper, never touching it
  distance_max_m: 2.5          # 10 objects per 9.7 m2: the clutter of 40 objects in 6 x 6 m
  bearing_deg: 90.0
  gap_m: 0.02

episodes:
  n_episodes: 3000
  seed: 2007
  workers: 2
  out_dir: data/episodes
  chunk_size: 25

learning:                     # the protocol of Sec. V-A
  n_test: 1000                # held out; plays no part in any choice
  n_relief: 1000              # give the ReliefF weights; the rest choose the threshold
  relieff_neighbors: 10
  candidate_counts: [5, 10, 20, 35, 50, 75, 100, 150, 200, 300, 400, 600, 800]
  svm_c: 1.0
  split_seed: 2007
  spread_seeds: [1, 2, 3, 4, 5]
  curve_sizes: [100, 200, 500, 1000, 2000]
  models_path: data/models/affordances.json
  stability_episodes: 300     # test episodes replayed with every object nudged ...
  stability_shift_m: 0.005    # ... by up to 5 mm in x and y ...
  stability_yaw_deg: 0.5      # ... and 0.5 deg: how often does the physics flip a label?

scene_sweep:                  # how far out the objects lie changes what there is to learn
  distance_max_m: [1.3, 1.8, 2.5]
  n_episodes: 1500            # a third each: ReliefF, threshold choice, test
  seeds: [1, 2]
  out_dir: data/scene_sweep

generalization:               # Table I (Sec. V-C): one object ahead, forward action only
  action: forward
  episodes_per_shape: 1250    # one dataset per shape: 4 x 1250 episodes
  seed: 2008
  workers: 2
  out_dir: data/generalization
  chunk_size: 50
  size_min_m: 0.2
  size_max_m: 0.4
  gap_min_m: 0.02             # robot front to the object's footprint circle, along the path
  gap_max_m: 0.3              # met well before the 0.54 m that forward needs to succeed
  lateral_max_m: 0.15         # object centre within the robot's 0.33 m wide corridor
  n_test_per_shape: 250       # held out per shape and split; plays no part in any choice
  n_relief: 500               # per case, shared equally by the case's shapes
  n_select: 500
  split_seeds: [1, 2, 3, 4, 5]

reality:                      # Sec. V-D: how the "real" robot differs from the training world
  range_noise_std_m: 0.01     # SICK LMS200: range error of the order of 1 cm
  dropout_share: 0.02         # lost echoes read max range
  pixel_dropout_share: 0.02   # ... and lost at 360 x 360, after averaging: unknown pixels (docs/perception.md)
  tilt_std_deg: 0.5           # scanner pitch and roll offset, per scan
  downscale: 2                # read 720 x 720, average valid readings to 360 x 360 (Sec. IV-A)
  mass_spread: 0.3            # per object: nominal x U(0.7, 1.3)
  friction_spread: 0.3
  pose_std_m: 0.02            # robot start pose error, per scan and per action run
  pose_std_deg: 2.0

sim_to_real:                  # Fig. 6: one object over a grid of placements
  shapes: [box, cylinder_upright]
  size_m: 0.3
  distances_m: [0.5, 0.7, 0.9, 1.1, 1.3]
  bearings_deg: [-60, -40, -20, 0, 20, 40, 60]
  office_distances_m: [0.6]    # the office objects: each on every action's heading (one action in play)
  office_bearings_deg: [-60, -40, -20, 0, 20, 40, 60]
  repeats: 2
  seed: 2007
  record_placements: 4
  ablation_every: 2           # the profile's ablation on every 2nd Fig. 6 placement
  workers: 2


room:                         # the walled room of Sec. V-B, centred on the robot's start
  size_m: 6.0                 # inner side of the square room
  wall_thickness_m: 0.1
  wall_height_m: 0.6
  n_objects: 40
  shapes: [box, sphere, cylinder_upright, cylinder_lying]
  size_min_m: 0.2
  size_max_m: 0.4
  gap_m: 0.05                 # between objects, to the walls and to the robot's start

wandering:                    # the room runs: every controller in the same rooms and seeds
  n_rooms: 5
  n_actions: 80               # actions per run (one controller in one room)
  seed: 2007
  obstacle_margin_m: 0.05     # obstacle avoidance: clearance around the swept footprint
  obstacle_floor_m: 0.03      # obstacle avoidance: points above this are obstacles
  decision_margin: 1.0        # act on a model's decision value above this (the SVM's margin), not above 0 (a deviation, docs/wandering.md)
  turn_in_place_deg: [90, 180]   # a random turn is a turn on the spot by an angle in this range, either side (docs/wandering.md)
  variants_run: true          # also run each deviation removed from the deployed robot and added to the paper's (reported apart)
  record_every: 8
  economy_repeats: 15
  workers: 2                  # processes for the untimed runs; the timed ones (wandering.TIMED) stay in the notebook's process, alone

experience:                   # the robot's own bumps (a deviation, docs/deviations.md): walks through training rooms
  n_rooms: 20                 # rooms drawn like `room`, from their own seed (never the wandering rooms)
  steps_per_room: 150         # states per walk, each scanned and labeled by trying every action from it
  policy: random              # the walking robot's moves: random, or mixed (half the time the first success)
  seed: 1977
  workers: 2
  out_dir: data/experience
  test_share: 0.3             # whole walks held out for the test
  max_features: 200           # the paper's 100-400; 400 lost twice as much under 1 cm range noise (docs/wandering.md)
  models_path: data/models_experienced/affordances.json

perception_study:             # normal estimator x training noise, measured side by side (06, README)
  n_episodes: 1500            # the first 1500 episodes, rescanned: a third each for ReliefF, threshold, test
  noise_std_m: [0.0, 0.005, 0.01]
  supports_m: [0.02, 0.04, 0.06]   # the plane variants; central is always one
  split_seed: 1
  seed: 2007
  floor_draws: 5
  harsh_range_noise_std_m: 0.02   # a second reality profile: 2 cm per reading, 1 cm per averaged pixel
  workers: 2
  out_dir: data/perception_study

missing_data:                 # unknown is not free: lost echoes, sparse clouds, a camera's view (06, docs/perception.md)
  n_scenes: 400                # test episodes of the learning split, rescanned
  lost_shares: [0.02, 0.05]   # hit pixels lost at 360 x 360 (a SICK reads max range)
  noise_std_m: 0.01           # ... and with 1 cm of range noise on top
  sparse_share: 0.15          # a dense cloud decimated at random to 15% of its points
  row_step: 4                 # ... and to every 4th scan row
  camera_fov_deg: [87, 58]    # a depth camera's view centred on the heading
  seed: 2007
  workers: 2

curiosity:                    # beyond the paper: curiosity-driven learning (ICDL 2007; notebook 07, docs/curiosity.md)
  seeds: [1, 2, 3, 4, 5]      # one split (learning's sizes) and stream order each
  bootstrap_sizes: [50, 100]  # random interactions before curiosity starts
  band_widths: [1.0, 0.5]     # |w.x + b| < width x margin: interact; the first is the headline (2.0: ~1500 interactions, 4x the time)
  n_features: 100             # top ReliefF features per action (the paper's models: 100-400)
  retrain_every: 20           # an action's SVM refitted after every 20 of its new interactions
  refresh_every: 0            # ReliefF re-run every n interactions; 0: the bootstrap's features kept
  budgets: [50, 100, 150, 200, 300, 400, 600, 800, 1000, 1500, 2000]   # interactions per action scored
  live_scenes: 60             # the live demo against traversa/Scene-v0: scenes of the stream ...
  live_bootstrap: 10          # ... the first 10 with every action tried

learning_while_wandering:     # beyond the paper: the robot improves from its own wandering (notebook 08)
  seed: 2027
  rounds: 4                   # privileged rounds after round 0 (the episodes' models)
  rooms_per_round: 5          # training rooms of `experience` wandered per round
  steps_per_room: 150         # actions per wander (as the walks'); every state met is labelled by all seven
  max_labelled_states: 3000   # the budget of the deployed models' walks
  one_outcome_steps: 4500     # the robot's own steps, one outcome each (and the random walks'): an afternoon
  relearn_every: 750          # one-outcome models relearned and scored every 750 steps
  epsilon: 0.2                # exploration: another action than the decision on a fifth of the steps ...
  band: 1.0                   # ... one the models are unsure of, |f| < 1 (notebook 07's band); 0: any of the seven
  margins: [1.0, 1.25, 1.5]   # after each privileged relearn, its runs in the round's training rooms at each margin ...
  distance_share: 0.95        # ... choose the most cautious that keeps 95% of the best distance (never the evaluation rooms)
  final_rooms: 20             # the last points, the oracle and today's robot also scored in 15 more rooms (04's 5 first): the targets judged there
  workers: 2
  models_path: data/learning_while_wandering/affordances.json

engine:                       # where the parallel loops run (docs/cluster.md); no result depends on it
  scheduler: null             # tcp://HOST:PORT of a running dask scheduler; null: a LocalCluster of each section's workers
