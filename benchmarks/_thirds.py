"""What the side experiments share: a dataset made from ``params`` and the paper's
protocol on it at a third per part (ReliefF, threshold choice, test), as ``sweep.evaluate``
splits its datasets."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from traversa.experiments.episodes import generate
from traversa.learning import training
from traversa.storage import dataset


def generate_and_learn(params, out: Path, workers: int):
    """(dataset, protocol result) of ``params.episodes`` generated into ``out``."""
    generate(params, out_dir=out, workers=workers, progress=False)
    data = dataset.load_dataset(out, params)
    n = data.features.shape[0]
    protocol = dataclasses.replace(params.learning, n_test=n // 3, n_relief=n // 3)
    return data, training.run_protocol(data.features, data.labels, data.actions, protocol, 2007)
