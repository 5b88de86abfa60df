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
