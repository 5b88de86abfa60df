# The pipeline: heavy generation as CLI stages writing data/, one papermill-executed
# notebook per paper section writing reports/. Run with `make reproduce` (or, with the
# virtual environment active, `dvc repro`).
stages:
  episodes:
    cmd: traversa generate --params params.yaml --quiet
    deps:
      - traversa/scene.py
      - traversa/robot.py
      - traversa/sim.py
      - traversa/scanner.py
      - traversa/features.py
      - traversa/episodes.py
      - traversa/dataset.py
      - traversa/raycast.py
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
      - traversa/report.py
      - traversa/record.py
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
    metrics:
      - reports/metrics/class_balance.json:
          cache: false

  learn:
    cmd: traversa learn --params params.yaml
    deps:
      - data/episodes
      - traversa/relieff.py
      - traversa/learn.py
      - traversa/models.py
    params:
      - learning
    outs:
      - data/models

  02_learning:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/02_learning.ipynb reports/02_learning.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - notebooks/02_learning.ipynb
      - data/episodes
      - data/models
      - traversa/learn.py
      - traversa/relieff.py
      - traversa/report.py
    params:
      - learning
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
    metrics:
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
      - traversa/report.py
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
    metrics:
      - reports/metrics/relevant_grids.json:
          cache: false

  04_wandering:
    cmd: >-
      papermill -k python3 --no-progress-bar
      notebooks/04_wandering.ipynb reports/04_wandering.ipynb
      -p params_path params.yaml -p reports_dir reports
    deps:
      - notebooks/04_wandering.ipynb
      - data/models
      - traversa/wandering.py
      - traversa/room.py
      - traversa/baselines.py
      - traversa/control.py
      - traversa/models.py
      - traversa/sim.py
      - traversa/raycast.py
      - traversa/scanner.py
      - traversa/features.py
      - traversa/robot.py
      - traversa/scene.py
      - traversa/record.py
      - traversa/report.py
    params:
      - world
      - robot
      - actions
      - scanner
      - features
      - room
      - wandering
      # load_models checks the models' fingerprint of the dataset and learning parameters
      - scenes
      - episodes.seed
      - episodes.chunk_size
      - learning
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
      - reports/recordings/04_wandering.rrd:
          cache: false
    metrics:
      - reports/metrics/wandering.json:
          cache: false
      - reports/metrics/economy.json:
          cache: false
