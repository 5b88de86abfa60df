# The pipeline: heavy generation as CLI stages writing data/, one papermill-executed
# notebook per paper section writing reports/. Run with `make reproduce` (or, with the
# virtual environment active, `dvc repro`).
stages:
  episodes:
    cmd: traversa generate --params params.yaml --quiet
    deps:
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/cli.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/episodes.py
      - traversa/fingerprints.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - scenes
      - episodes.n_episodes
      - episodes.seed
      - episodes.chunk_size
      - episodes.out_dir
    outs:
      - data/episodes

  01_perception:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/01_perception.ipynb reports/01_perception.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - notebooks/01_perception.ipynb
      - data/episodes
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/episodes.py
      - traversa/fingerprints.py
      - traversa/palette.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/reporting/__init__.py
      - traversa/reporting/claims.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/drawing.py
      - traversa/reporting/outputs.py
      - traversa/reporting/perception_figures.py
      - traversa/reporting/style.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/storage/recording_views.py
      - traversa/storage/recordings.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - scenes
      - episodes.out_dir
    outs:
      - reports/01_perception.ipynb:
          cache: false
      - reports/figures/fig1_scene.png:
          cache: false
      - reports/figures/fig2_perception.png:
          cache: false
      - reports/figures/class_balance.png:
          cache: false
      - reports/recordings/01_episode.rrd:
          cache: false
      - reports/metrics/class_balance.json:
          cache: false

  learn:
    cmd: traversa learn --params params.yaml --timings reports/metrics/learn_times.json
    deps:
      - data/episodes
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/cli.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/errors.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/models.py
      - traversa/learning/protocol_files.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
    params:
      - learning
    outs:
      - data/models
      # the times apart: a re-run writes the same models, keeping 02 on
      - reports/metrics/learn_times.json:
          cache: false

  scene_sweep:
    cmd: traversa sweep --params params.yaml --quiet
    deps:
      - data/episodes
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/cli.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/episodes.py
      - traversa/experiments/sweep.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/models.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - scenes
      - episodes.seed
      - episodes.chunk_size
      - learning
      - scene_sweep
    outs:
      - data/scene_sweep

  02_learning:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/02_learning.ipynb reports/02_learning.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - notebooks/02_learning.ipynb
      - data/episodes
      - data/models
      - data/scene_sweep
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/episodes.py
      - traversa/experiments/label_noise.py
      - traversa/experiments/sweep.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/models.py
      - traversa/learning/protocol_files.py
      - traversa/learning/relieff.py
      - traversa/learning/studies.py
      - traversa/learning/training.py
      - traversa/palette.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/reporting/__init__.py
      - traversa/reporting/claims.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/learning_figures.py
      - traversa/reporting/outputs.py
      - traversa/reporting/style.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - learning
      - world
      - robot
      - actions
      - scenes
      - scene_sweep
    outs:
      - reports/02_learning.ipynb:
          cache: false
      - reports/figures/search_curves.png:
          cache: false
      - reports/figures/learning_curve.png:
          cache: false
      - reports/figures/ablation.png:
          cache: false
      - reports/tables/learning_summary.csv:
          cache: false
      - reports/tables/learning_spread.csv:
          cache: false
      - reports/tables/learning_curve.csv:
          cache: false
      - reports/tables/learning_ablation.csv:
          cache: false
      - reports/tables/label_noise.csv:
          cache: false
      - reports/tables/scene_sweep.csv:
          cache: false
      - reports/tables/search_curves.csv:
          cache: false
      - reports/figures/scene_sweep.png:
          cache: false
      - reports/metrics/learning.json:
          cache: false

  03_relevant_grids:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/03_relevant_grids.ipynb reports/03_relevant_grids.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - notebooks/03_relevant_grids.ipynb
      - data/episodes
      - data/models
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/errors.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/models.py
      - traversa/learning/protocol_files.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/palette.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/reporting/__init__.py
      - traversa/reporting/claims.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/grid_claims.py
      - traversa/reporting/grid_figures.py
      - traversa/reporting/learning_figures.py
      - traversa/reporting/outputs.py
      - traversa/reporting/style.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
    params:
      - learning
      - features
    outs:
      - reports/03_relevant_grids.ipynb:
          cache: false
      - reports/figures/fig4_relevant_grids.png:
          cache: false
      - reports/figures/relieff_weights.png:
          cache: false
      - reports/figures/channel_shares.png:
          cache: false
      - reports/tables/channel_shares.csv:
          cache: false
      - reports/metrics/relevant_grids.json:
          cache: false

  experience:
    cmd: traversa generate --params params.yaml --section experience --quiet
    deps:
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/cli.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/control/__init__.py
      - traversa/control/priorities.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/episodes.py
      - traversa/experiments/experience.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/models.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/room.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - room
      - experience.n_rooms
      - experience.steps_per_room
      - experience.policy
      - experience.seed
      - experience.out_dir
    outs:
      - data/experience

  learn_experienced:
    cmd: >-
      traversa learn --params params.yaml --section experience
      --timings reports/metrics/learn_experienced_times.json
    deps:
      - data/episodes
      - data/experience
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/cli.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/control/__init__.py
      - traversa/control/priorities.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/episodes.py
      - traversa/experiments/experience.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/models.py
      - traversa/learning/protocol_files.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/room.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - learning
      - experience
    outs:                     # the deployed models are committed: `traversa predict` uses them
      - data/models_experienced/affordances.json:
          cache: false
      - data/models_experienced/relieff_weights.npy
      - data/models_experienced/protocol_summary.csv
      - data/models_experienced/search_curves.csv
      - reports/metrics/learn_experienced_times.json:
          cache: false

  04_wandering:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/04_wandering.ipynb reports/04_wandering.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - notebooks/04_wandering.ipynb
      - data/models
      - data/models_experienced/affordances.json
      - data/models_experienced/relieff_weights.npy
      - data/models_experienced/protocol_summary.csv
      - data/models_experienced/search_curves.csv
      - data/experience
      - data/episodes
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/control/__init__.py
      - traversa/control/baselines.py
      - traversa/control/controller.py
      - traversa/control/priorities.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/deviations.py
      - traversa/experiments/economy_counts.py
      - traversa/experiments/episodes.py
      - traversa/experiments/experience.py
      - traversa/experiments/wander_recording.py
      - traversa/experiments/wandering.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/known.py
      - traversa/learning/models.py
      - traversa/learning/protocol_files.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/palette.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/reporting/__init__.py
      - traversa/reporting/claims.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/drawing.py
      - traversa/reporting/learning_figures.py
      - traversa/reporting/outputs.py
      - traversa/reporting/style.py
      - traversa/reporting/wander_figures.py
      - traversa/reporting/wandering_views.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/storage/recording_views.py
      - traversa/storage/recordings.py
      - traversa/storage/wander_views.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/room.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - room
      # wandering but its workers: no result depends on them
      - wandering.n_rooms
      - wandering.n_actions
      - wandering.seed
      - wandering.obstacle_margin_m
      - wandering.obstacle_floor_m
      - wandering.decision_margin
      - wandering.turn_in_place_deg
      - wandering.variants_run
      - wandering.record_every
      - wandering.economy_repeats
      # load_models checks the models' fingerprint of the dataset and learning parameters
      - scenes
      - episodes.seed
      - episodes.chunk_size
      - learning
      - experience
    outs:
      - reports/04_wandering.ipynb:
          cache: false
      - reports/figures/fig5_wandering.png:
          cache: false
      - reports/figures/wandering_comparison.png:
          cache: false
      - reports/tables/wandering_runs.csv:
          cache: false
      - reports/tables/economy.csv:
          cache: false
      - reports/tables/decision_economy.csv:
          cache: false
      - reports/tables/experience_accuracy.csv:
          cache: false
      - reports/recordings/04_wandering.rrd:
          cache: false
      - reports/metrics/wandering.json:
          cache: false
      - reports/metrics/economy.json:
          cache: false
      - reports/metrics/experience.json:
          cache: false

  generalization_episodes:
    cmd: traversa generate --params params.yaml --section generalization --quiet
    deps:
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/cli.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/episodes.py
      - traversa/experiments/single_object.py
      - traversa/fingerprints.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - generalization.action
      - generalization.episodes_per_shape
      - generalization.seed
      - generalization.out_dir
      - generalization.chunk_size
      - generalization.size_min_m
      - generalization.size_max_m
      - generalization.gap_min_m
      - generalization.gap_max_m
      - generalization.lateral_max_m
    outs:
      - data/generalization

  05_generalization:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/05_generalization.ipynb reports/05_generalization.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - notebooks/05_generalization.ipynb
      - data/generalization
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/episodes.py
      - traversa/experiments/generalization.py
      - traversa/experiments/single_object.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/models.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/palette.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/reporting/__init__.py
      - traversa/reporting/claims.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/drawing.py
      - traversa/reporting/generalization_figures.py
      - traversa/reporting/generalization_views.py
      - traversa/reporting/outputs.py
      - traversa/reporting/style.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - generalization
      - learning.relieff_neighbors
      - learning.candidate_counts
      - learning.svm_c
    outs:
      - reports/05_generalization.ipynb:
          cache: false
      - reports/table1.csv:
          cache: false
      - reports/table1.md:
          cache: false
      - reports/figures/table1_heatmap.png:
          cache: false
      - reports/figures/table1_scenes.png:
          cache: false
      - reports/metrics/generalization.json:
          cache: false

  perception_study:
    cmd: >-
      traversa study --params params.yaml --quiet
      --timings reports/metrics/perception_study_times.json
    deps:
      - data/episodes
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/cli.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/office.py
      - traversa/experiments/perception_study.py
      - traversa/experiments/reality.py
      - traversa/experiments/sim_to_real.py
      - traversa/experiments/study_labels.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/known.py
      - traversa/learning/models.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/perception/tilt.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - scenes
      - episodes.seed
      - episodes.chunk_size
      - learning
      - reality
      - sim_to_real
      - perception_study.n_episodes
      - perception_study.noise_std_m
      - perception_study.supports_m
      - perception_study.split_seed
      - perception_study.seed
      - perception_study.floor_draws
      - perception_study.harsh_range_noise_std_m
      - perception_study.out_dir
    outs:
      # 12 KB of results, committed: a fresh clone keeps this stage (see data/README.md)
      - data/perception_study:
          cache: false
      # the feature times apart: a re-run writes the same results
      - reports/metrics/perception_study_times.json:
          cache: false

  missing_data:
    cmd: >-
      traversa missing --params params.yaml --quiet
      --table reports/tables/missing_data.csv --metrics reports/metrics/missing_data.json
      --timings reports/metrics/missing_data_times.json
    deps:
      - data/episodes
      - data/models
      - data/models_experienced
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/cli.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/missing_data.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/known.py
      - traversa/learning/models.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/perception/__init__.py
      - traversa/perception/clouds/__init__.py
      - traversa/perception/clouds/pointcloud.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - scenes
      - episodes.out_dir
      - learning.n_test
      - learning.n_relief
      - learning.split_seed
      - learning.models_path
      - experience.models_path
      - missing_data
    outs:
      - reports/tables/missing_data.csv:
          cache: false
      # the feature times apart: a re-run writes the same results
      - reports/metrics/missing_data.json:
          cache: false
      - reports/metrics/missing_data_times.json:
          cache: false

  06_sim_to_real:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/06_sim_to_real.ipynb reports/06_sim_to_real.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - reports/metrics/missing_data.json
      - reports/metrics/missing_data_times.json
      - reports/tables/missing_data.csv
      - notebooks/06_sim_to_real.ipynb
      - data/models
      - data/models_experienced/affordances.json
      - data/perception_study
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/control/__init__.py
      - traversa/control/priorities.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/episodes.py
      - traversa/experiments/experience.py
      - traversa/experiments/office.py
      - traversa/experiments/perception_study.py
      - traversa/experiments/real_scans.py
      - traversa/experiments/reality.py
      - traversa/experiments/reality_recording.py
      - traversa/experiments/sim_to_real.py
      - traversa/experiments/study_labels.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/known.py
      - traversa/learning/models.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/palette.py
      - traversa/perception/__init__.py
      - traversa/perception/clouds/__init__.py
      - traversa/perception/clouds/cloud_formats.py
      - traversa/perception/clouds/input_files.py
      - traversa/perception/clouds/inputs.py
      - traversa/perception/clouds/levelling.py
      - traversa/perception/clouds/pointcloud.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/perception/tilt.py
      - traversa/reporting/__init__.py
      - traversa/reporting/baselines.py
      - traversa/reporting/claims.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/drawing.py
      - traversa/reporting/missing_data_views.py
      - traversa/reporting/outputs.py
      - traversa/reporting/sim_to_real_figures.py
      - traversa/reporting/study_table.py
      - traversa/reporting/style.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/storage/placement_views.py
      - traversa/storage/recording_views.py
      - traversa/storage/recordings.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/room.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:                   # the models' fingerprint covers the dataset's sections
      - world
      - robot
      - actions
      - scanner
      - features
      - scenes
      - episodes.seed
      - episodes.chunk_size
      - learning
      - reality
      - sim_to_real
      - perception_study
    outs:
      - reports/06_sim_to_real.ipynb:
          cache: false
      - reports/figures/fig6_sim_to_real.png:
          cache: false
      - reports/figures/fig6_placements.png:
          cache: false
      - reports/figures/sim_to_real_office.png:
          cache: false
      - reports/figures/sim_to_real_accuracy.png:
          cache: false
      - reports/tables/sim_to_real.csv:
          cache: false
      - reports/tables/sim_to_real_ablation.csv:
          cache: false
      - reports/tables/sim_to_real_office.csv:
          cache: false
      - reports/tables/sim_to_real_noise_shift.csv:
          cache: false
      - reports/tables/sim_to_real_noise_features.csv:
          cache: false
      - reports/tables/perception_study.csv:
          cache: false
      - reports/tables/real_scans.csv:
          cache: false
      - reports/figures/real_scans.png:
          cache: false
      - reports/recordings/06_sim_to_real.rrd:
          cache: false
      - reports/metrics/sim_to_real.json:
          cache: false

  # beyond the paper: the authors' ICDL 2007 sequel, and the Gymnasium environments
  07_curiosity:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/07_curiosity.ipynb reports/07_curiosity.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - notebooks/07_curiosity.ipynb
      - data/episodes
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/engine.py
      - traversa/envs/__init__.py
      - traversa/envs/registration.py
      - traversa/envs/source.py
      - traversa/envs/world_envs.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/curiosity.py
      - traversa/experiments/episodes.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/models.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/palette.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/reporting/__init__.py
      - traversa/reporting/claims.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/curiosity_verdict.py
      - traversa/reporting/outputs.py
      - traversa/reporting/style.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/room.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - curiosity
      - learning.n_test
      - learning.n_relief
      - learning.relieff_neighbors
      - learning.svm_c
      # load_dataset checks the dataset's fingerprint; the live demo rebuilds its scenes
      - world
      - robot
      - actions
      - scanner
      - features
      - scenes
      - episodes.seed
      - episodes.chunk_size
      - episodes.out_dir
    outs:
      - reports/07_curiosity.ipynb:
          cache: false
      - reports/figures/curiosity_curves.png:
          cache: false
      - reports/tables/curiosity_curves.csv:
          cache: false
      - reports/metrics/curiosity.json:
          cache: false

  # beyond the paper: the robot learning from its own wandering
  learning_while_wandering:
    cmd: >-
      traversa wander-learn --params params.yaml --quiet
      --timings reports/metrics/learning_while_wandering_times.json
    deps:
      - data/episodes
      - data/experience
      - data/models
      - data/models_experienced/affordances.json
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/cli.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/control/__init__.py
      - traversa/control/baselines.py
      - traversa/control/controller.py
      - traversa/control/priorities.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/deviations.py
      - traversa/experiments/economy_counts.py
      - traversa/experiments/episodes.py
      - traversa/experiments/experience.py
      - traversa/experiments/learning_while_wandering.py
      - traversa/experiments/wander_learning.py
      - traversa/experiments/wandering.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/known.py
      - traversa/learning/models.py
      - traversa/learning/protocol_files.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/room.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - room
      - wandering.n_rooms
      - wandering.n_actions
      - wandering.seed
      - wandering.obstacle_margin_m
      - wandering.obstacle_floor_m
      - wandering.decision_margin
      - wandering.turn_in_place_deg
      - wandering.record_every
      # load_models checks the models' fingerprints; the training rooms are the walks'
      - scenes
      - episodes.seed
      - episodes.chunk_size
      - learning
      - experience
      # learning_while_wandering but its workers: no result depends on them
      - learning_while_wandering.seed
      - learning_while_wandering.rounds
      - learning_while_wandering.rooms_per_round
      - learning_while_wandering.steps_per_room
      - learning_while_wandering.max_labelled_states
      - learning_while_wandering.one_outcome_steps
      - learning_while_wandering.relearn_every
      - learning_while_wandering.epsilon
      - learning_while_wandering.band
      - learning_while_wandering.margins
      - learning_while_wandering.distance_share
      - learning_while_wandering.models_path
    outs:
      # 49 KB, committed: a fresh clone keeps this 17-minute stage (see data/README.md)
      - data/learning_while_wandering/affordances.json:
          cache: false
      - reports/tables/learning_while_wandering.csv:
          cache: false
      - reports/metrics/learning_while_wandering.json:
          cache: false
      - reports/metrics/learning_while_wandering_times.json:
          cache: false

  08_learning_while_wandering:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/08_learning_while_wandering.ipynb reports/08_learning_while_wandering.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - notebooks/08_learning_while_wandering.ipynb
      - reports/metrics/learning_while_wandering.json
      - reports/tables/learning_while_wandering.csv
      - data/learning_while_wandering/affordances.json
      - traversa/__init__.py
      - traversa/blas.py
      - traversa/config.py
      - traversa/config_rules.py
      - traversa/control/__init__.py
      - traversa/control/baselines.py
      - traversa/control/controller.py
      - traversa/control/priorities.py
      - traversa/engine.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/deviations.py
      - traversa/experiments/economy_counts.py
      - traversa/experiments/episodes.py
      - traversa/experiments/experience.py
      - traversa/experiments/learning_while_wandering.py
      - traversa/experiments/wander_learning.py
      - traversa/experiments/wander_recording.py
      - traversa/experiments/wandering.py
      - traversa/fingerprints.py
      - traversa/learning/__init__.py
      - traversa/learning/known.py
      - traversa/learning/models.py
      - traversa/learning/protocol_files.py
      - traversa/learning/relieff.py
      - traversa/learning/training.py
      - traversa/palette.py
      - traversa/perception/__init__.py
      - traversa/perception/features.py
      - traversa/perception/plane_fit.py
      - traversa/perception/scanner.py
      - traversa/reporting/__init__.py
      - traversa/reporting/claims.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/lww_views.py
      - traversa/reporting/outputs.py
      - traversa/reporting/style.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
      - traversa/storage/dataset.py
      - traversa/storage/recording_views.py
      - traversa/storage/recordings.py
      - traversa/storage/wander_views.py
      - traversa/study_params.py
      - traversa/world/__init__.py
      - traversa/world/bodies.py
      - traversa/world/raycast.py
      - traversa/world/robot.py
      - traversa/world/room.py
      - traversa/world/rotations.py
      - traversa/world/scene.py
      - traversa/world/sim.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - room
      - wandering
      - scenes
      - episodes.seed
      - episodes.chunk_size
      - learning
      - experience
      - learning_while_wandering
    outs:
      - reports/08_learning_while_wandering.ipynb:
          cache: false
      - reports/figures/learning_while_wandering.png:
          cache: false
      - reports/recordings/08_learning_while_wandering.rrd:
          cache: false

  # The only metrics DVC prints and diffs: a file per headline quantity, with the same
  # columns (traversa, paper, majority, random), copied from the metrics files.
  headline:
    cmd: python -m traversa.reporting.headline
    deps:
      - reports/metrics/economy.json
      - reports/metrics/learning.json
      - reports/metrics/sim_to_real.json
      - reports/metrics/wandering.json
      - traversa/__init__.py
      - traversa/errors.py
      - traversa/reporting/__init__.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/headline.py
      - traversa/reporting/outputs.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
    metrics:
      - reports/metrics/headline/economy_ray_saving.json:
          cache: false
      - reports/metrics/headline/economy_scan_time_saving.json:
          cache: false
      - reports/metrics/headline/learning_accuracy_best_action.json:
          cache: false
      - reports/metrics/headline/learning_accuracy_mean_action.json:
          cache: false
      - reports/metrics/headline/learning_accuracy_worst_action.json:
          cache: false
      - reports/metrics/headline/learning_balanced_accuracy_worst_action.json:
          cache: false
      - reports/metrics/headline/sim_to_real_fig6_reality.json:
          cache: false
      - reports/metrics/headline/sim_to_real_office_reality.json:
          cache: false
      - reports/metrics/headline/wandering_distance_m_as_paper.json:
          cache: false
      - reports/metrics/headline/wandering_distance_m_deployed.json:
          cache: false
      - reports/metrics/headline/wandering_stops_as_paper.json:
          cache: false
      - reports/metrics/headline/wandering_stops_deployed.json:
          cache: false

  # The claims ledger: every claim of the paper judged by its rule in claims.yaml on the
  # metrics (tests/reporting/test_claims.py recomputes it); README's results table is its
  # summary.
  claims:
    cmd: python -m traversa.reporting.claims
    deps:
      - claims.yaml
      - reports/metrics/class_balance.json
      - reports/metrics/curiosity.json
      - reports/metrics/economy.json
      - reports/metrics/generalization.json
      - reports/metrics/learning.json
      - reports/metrics/learning_while_wandering.json
      - reports/metrics/relevant_grids.json
      - reports/metrics/sim_to_real.json
      - reports/metrics/wandering.json
      - traversa/__init__.py
      - traversa/errors.py
      - traversa/reporting/__init__.py
      - traversa/reporting/claims.py
      - traversa/reporting/claims_rules.py
      - traversa/reporting/outputs.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
    outs:
      - reports/claims.md:
          cache: false
      - reports/metrics/claims.json:
          cache: false

  # README's result tables, written from the metrics (tests/test_readme.py checks them);
  # persist: the rest of README is prose, kept as it is.
  readme:
    cmd: python -m traversa.reporting.readme
    deps:
      - reports/metrics/claims.json
      - reports/metrics/class_balance.json
      - reports/metrics/curiosity.json
      - reports/metrics/economy.json
      - reports/metrics/experience.json
      - reports/metrics/generalization.json
      - reports/metrics/learning.json
      - reports/metrics/missing_data.json
      - reports/metrics/missing_data_times.json
      - reports/metrics/perception_study_times.json
      - reports/metrics/relevant_grids.json
      - reports/metrics/sim_to_real.json
      - reports/metrics/wandering.json
      - traversa/__init__.py
      - traversa/errors.py
      - traversa/experiments/__init__.py
      - traversa/experiments/study_labels.py
      - traversa/reporting/__init__.py
      - traversa/reporting/missing_data_views.py
      - traversa/reporting/outputs.py
      - traversa/reporting/readme.py
      - traversa/reporting/study_table.py
      - traversa/storage/__init__.py
      - traversa/storage/atomic.py
    outs:
      - README.md:
          cache: false
          persist: true


# The curves a researcher compares between runs: `dvc plots show` draws them from the
# committed tables, `dvc plots diff <rev> ...` overlays revisions (colour: revision). The
# by_action, by_controller and curiosity templates are .dvc/plots/*.json (one panel per
# action, controller or bootstrap size); `dvc plots show` writes dvc_plots/ (not committed).
plots:
  - learning curve:
      template: by_action
      x: size
      y:
        reports/tables/learning_curve.csv: test_accuracy
      x_label: training episodes (log)
      y_label: test accuracy
  - threshold search:
      template: by_action
      x: m
      y:
        reports/tables/search_curves.csv: selection_accuracy
      x_label: features kept (top m by ReliefF weight, log)
      y_label: accuracy on the selection part
  - scene sweep:
      template: simple
      x: distance_max_m
      y:
        reports/tables/scene_sweep.csv: [test_accuracy, balanced_accuracy, majority_accuracy]
      x_label: objects scattered out to (m)
      y_label: test accuracy, mean over actions and splits
  - curiosity curves:
      template: curiosity
      x: budget
      y:
        reports/tables/curiosity_curves.csv: mean
      x_label: labelled episodes (budget)
      y_label: test accuracy, mean over repeats
  - wandering distance per room:
      template: by_controller
      x: room
      y:
        reports/tables/wandering_runs.csv: distance_m
      x_label: room
      y_label: distance driven (m)
  - wandering stops per room:
      template: by_controller
      x: room
      y:
        reports/tables/wandering_runs.csv: stops
      x_label: room
      y_label: stops at objects
