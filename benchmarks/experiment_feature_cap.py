"""How many features the deployed models may keep: each cap of ``experience.max_features``
learned on the committed episodes and walks, then read by the missing-data study (its 400
unseen scenes, dense, with 1 cm range noise, with lost echoes) and, with ``--wander``, run
as the deployed robot in notebook 04's rooms. Prints a table; asserts nothing.

Needs the pipeline's data (``dvc repro`` up to ``experience``). Models go to a temporary
folder, never to ``data/``.

    .venv/bin/python benchmarks/experiment_feature_cap.py [--caps 100 200 400] [--wander]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

from traversa.config import load_params
from traversa.experiments import experience, missing_data, wandering
from traversa.learning import models
from traversa.storage import dataset


def learn_capped(params, data, walks, cap: int, folder: Path) -> tuple[Path, float]:
    """The deployed models with at most ``cap`` features; (model file, mean test accuracy)."""
    capped = dataclasses.replace(
        params, experience=dataclasses.replace(params.experience, max_features=cap)
    )
    result = experience.learn_with_experience(data, walks, capped)
    path = folder / f"cap{cap}" / "affordances.json"
    path.parent.mkdir(parents=True)
    fingerprint = experience.models_fingerprint(capped)
    models.save_models(path, result.model_set(data.meta["headings_deg"], fingerprint))
    return path, float(result.summary()["test_accuracy"].mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--caps", type=int, nargs="+", default=[100, 200, 400])
    parser.add_argument("--wander", action="store_true", help="also run notebook 04's rooms")
    args = parser.parse_args()
    params = load_params(args.params)
    data = dataset.load_dataset(params.episodes.out_dir, params)
    walks = experience.load_walks(params)
    with tempfile.TemporaryDirectory() as tmp:
        paths, test = {}, {}
        for cap in args.caps:
            path, accuracy = learn_capped(params, data, walks, cap, Path(tmp))
            paths[f"cap {cap}"], test[f"cap {cap}"] = str(path), accuracy
            print(f"cap {cap}: learned, test accuracy (episodes and walks) {accuracy:.1%}")
        table, _ = missing_data.run_study(params, data, paths, progress=False)
        summary = missing_data.summary(table).set_index(["models", "condition"])["accuracy"]
        conditions = list(dict.fromkeys(summary.index.get_level_values("condition")))
        shown = [c for c in conditions if "read as misses" not in c and "camera" not in c]
        print(f"\n{'models':<8} {'test':>6} " + " ".join(f"{c[:22]:>22}" for c in shown))
        for name in paths:
            cells = " ".join(f"{summary[(name, c)]:>22.1%}" for c in shown)
            print(f"{name:<8} {test[name]:>6.1%} {cells}")
        if args.wander:
            scenes_only = models.load_models(params.learning.models_path)
            print(
                f"\n{'models':<8} {'stops':>6} {'distance (m)':>13}  (deployed robot, 04's rooms)"
            )
            for name, path in paths.items():
                mapping = {"experienced": models.load_models(path), "scenes_only": scenes_only}
                runs = wandering.run_table(
                    wandering.run_rooms(params, mapping, controllers=["affordance"])
                )
                print(f"{name:<8} {runs['stops'].mean():>6.1f} {runs['distance_m'].mean():>13.1f}")


if __name__ == "__main__":
    main()
