"""Storage of the labeled episode dataset: compact, atomic, resumable, validated on load.

Generation writes one compressed ``.npz`` per chunk of episodes into ``partial/``
(temp file, then rename), so an interrupted run keeps every finished chunk. When all
chunks exist they are merged into the final files; ``meta.json`` is written last and
marks a complete dataset.

Final layout of ``out_dir``::

    meta.json          counts, root seed, params fingerprint, class balance per action
    episodes.parquet   episode, seed, scene (JSON)
    outcomes.parquet   episode, action, heading_deg, success, progress_m, n_touched, ...
    features.npz       distance features (float32) and histogram counts (uint8)
"""

from __future__ import annotations

import dataclasses
import functools
import json
import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from traversa.config import FeatureParams, Params, ScannerParams
from traversa.errors import TraversaError, clip, read_document, shorten
from traversa.fingerprints import fingerprint as fingerprint_of
from traversa.perception import features as feature_module
from traversa.storage.atomic import atomic_write

FORMAT_VERSION = 1
_CHUNK_KEYS = (
    "episode",
    "seed",
    "scene_json",
    "distance_features",
    "histogram_features",
    "success",
    "progress_m",
    "n_touched",
    "max_object_shift_m",
    "steps",
)


class DatasetError(TraversaError):
    """A dataset that is missing, truncated, corrupt or made with other parameters."""


def sampler_description(sampler) -> dict:
    """What identifies a scene sampler (a frozen dataclass): its class and its fields."""
    if not dataclasses.is_dataclass(sampler):
        raise TypeError(f"a scene sampler must be a dataclass, got {type(sampler).__name__}")
    return {"sampler": type(sampler).__name__, **dataclasses.asdict(sampler)}


def fingerprint(params: Params, sampler=None) -> str:
    """Hash of every parameter that changes the episodes' content (not workers or paths).

    With a scene ``sampler`` (see ``episodes.EpisodeRunner``), its description stands in
    for the ``scenes`` section, which it replaces; without one the hash is as it always was.
    """
    relevant = {
        "world": dataclasses.asdict(params.world),
        "robot": dataclasses.asdict(params.robot),
        "actions": dataclasses.asdict(params.actions),
        "scanner": dataclasses.asdict(params.scanner),
        "features": dataclasses.asdict(params.features),
        "scenes": (
            dataclasses.asdict(params.scenes) if sampler is None else sampler_description(sampler)
        ),
        "seed": params.episodes.seed,
        "chunk_size": params.episodes.chunk_size,
        "format": FORMAT_VERSION,
    }
    return fingerprint_of(relevant)


@functools.lru_cache(maxsize=8)
def storage_layout(scanner: ScannerParams, feats: FeatureParams) -> tuple[np.ndarray, np.ndarray]:
    """Canonical indices of the distance features (stored as float32) and of the
    histogram features (small counts, stored as uint8). Cached (a chunk of episodes is
    packed in about the time the feature table takes to build); read-only arrays."""
    kinds = feature_module.feature_index_table(scanner, feats)["kind"].to_numpy()
    is_histogram = np.isin(kinds, ["phi", "theta"])
    layout = np.flatnonzero(~is_histogram), np.flatnonzero(is_histogram)
    for index in layout:
        index.flags.writeable = False
    return layout


def shares_to_counts(shares: np.ndarray, feats: FeatureParams) -> np.ndarray:
    """Histogram shares (count / pixels per grid) back to their uint8 pixel counts; fails
    loudly if the round trip would not give back the very same float32 values."""
    n_pixels = feats.grid_px**2
    counts = np.rint(shares.astype(np.float64) * n_pixels)
    if n_pixels > 255 or not np.array_equal(counts_to_shares(counts, feats), shares):
        raise ValueError("histogram features are not pixel shares of a grid; cannot store them")
    return counts.astype(np.uint8)


def pack_features(
    vectors: np.ndarray, scanner: ScannerParams, feats: FeatureParams
) -> tuple[np.ndarray, np.ndarray]:
    """(float32 distance features, uint8 histogram counts) of (n, features) vectors: a
    quarter of the bytes, and :func:`unpack_features` gives back the very same floats."""
    dist_idx, hist_idx = storage_layout(scanner, feats)
    distances = vectors[:, dist_idx].astype(np.float32)
    return distances, shares_to_counts(vectors[:, hist_idx], feats)


def unpack_features(
    distances: np.ndarray, counts: np.ndarray, scanner: ScannerParams, feats: FeatureParams
) -> np.ndarray:
    """The (n, features) float32 vectors that :func:`pack_features` packed."""
    dist_idx, hist_idx = storage_layout(scanner, feats)
    features = np.empty((distances.shape[0], len(dist_idx) + len(hist_idx)), dtype=np.float32)
    features[:, dist_idx] = distances
    features[:, hist_idx] = counts_to_shares(counts, feats)
    return features


def counts_to_shares(counts: np.ndarray, feats: FeatureParams) -> np.ndarray:
    """The float32 shares exactly as ``features.compute_features`` computes them (count /
    pixels per grid in float64, rounded to float32). Stored uint8 counts go through a table
    of those 256 values: the same bits, without a float64 copy of the whole matrix."""
    counts = np.asarray(counts)
    if counts.dtype == np.uint8:
        return _share_table(feats.grid_px**2)[counts]
    return (counts.astype(np.float64) / feats.grid_px**2).astype(np.float32)


@functools.lru_cache(maxsize=4)
def _share_table(n_pixels: int) -> np.ndarray:
    table = (np.arange(256, dtype=np.float64) / n_pixels).astype(np.float32)
    table.flags.writeable = False
    return table


def _save_npz(arrays: dict):
    """A compressed .npz writer whose bytes depend on the arrays only: numpy's own stamps
    each member with the current time, which would make equal datasets differ."""

    def write(tmp: Path) -> None:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            for name, array in arrays.items():
                info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                with archive.open(info, "w", force_zip64=True) as member:
                    np.lib.format.write_array(member, np.asanyarray(array), allow_pickle=False)

    return write


def _load_npz(path: Path, keys) -> dict:
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in keys if k not in data.files]
            if missing:
                raise DatasetError(f"{path}: missing array {missing[0]!r}")
            return {k: data[k] for k in keys}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        if isinstance(exc, DatasetError):
            raise
        raise DatasetError(
            f"{path}: truncated or corrupt ({type(exc).__name__}: {shorten(str(exc))})"
        ) from None


def chunk_path(partial_dir: Path, index: int) -> Path:
    return partial_dir / f"chunk_{index:05d}.npz"


def save_chunk(path: Path, arrays: dict) -> None:
    atomic_write(path, _save_npz(arrays))


def load_chunk(path: Path) -> dict:
    return _load_npz(path, _CHUNK_KEYS)


def chunk_is_complete(path: Path, expected_episodes: np.ndarray) -> bool:
    """A chunk file that loads and holds exactly the expected episodes."""
    if not path.exists():
        return False
    try:
        data = load_chunk(path)
    except DatasetError:
        return False
    return np.array_equal(data["episode"], expected_episodes)


def write_final(
    out_dir: Path, params: Params, chunks: list[dict], action_names, headings, sampler=None
) -> dict:
    """Merge chunks into the final files; ``meta.json`` last. Returns the metadata."""
    merged = {k: np.concatenate([c[k] for c in chunks]) for k in _CHUNK_KEYS}
    (out_dir / "meta.json").unlink(missing_ok=True)
    n = len(merged["episode"])
    episodes = pd.DataFrame(
        {"episode": merged["episode"], "seed": merged["seed"], "scene": merged["scene_json"]}
    )
    n_actions = len(action_names)
    outcomes = pd.DataFrame(
        {
            "episode": np.repeat(merged["episode"], n_actions),
            "action": np.tile(np.array(action_names), n),
            "heading_deg": np.tile(np.array(headings, dtype=np.float32), n),
            "success": merged["success"].reshape(-1),
            "progress_m": merged["progress_m"].reshape(-1),
            "n_touched": merged["n_touched"].reshape(-1),
            "max_object_shift_m": merged["max_object_shift_m"].reshape(-1),
            "steps": merged["steps"].reshape(-1),
        }
    )
    atomic_write(out_dir / "episodes.parquet", lambda t: episodes.to_parquet(t, index=False))
    atomic_write(out_dir / "outcomes.parquet", lambda t: outcomes.to_parquet(t, index=False))
    atomic_write(
        out_dir / "features.npz",
        _save_npz(
            {
                "episode": merged["episode"],
                "distance_features": merged["distance_features"],
                "histogram_features": merged["histogram_features"],
            }
        ),
    )
    share = merged["success"].mean(axis=0)
    meta = {
        "format_version": FORMAT_VERSION,
        "n_episodes": int(n),
        "root_seed": params.episodes.seed,
        "fingerprint": fingerprint(params, sampler),
        "n_features": int(
            merged["distance_features"].shape[1] + merged["histogram_features"].shape[1]
        ),
        "actions": list(action_names),
        "headings_deg": [float(h) for h in headings],
        "afforded_share": {a: round(float(s), 4) for a, s in zip(action_names, share, strict=True)},
    }
    if sampler is not None:
        meta["scene_sampler"] = sampler_description(sampler)
    atomic_write(out_dir / "meta.json", lambda t: t.write_text(json.dumps(meta, indent=2) + "\n"))
    return meta


def remove_partial(partial_dir: Path) -> None:
    shutil.rmtree(partial_dir, ignore_errors=True)


@dataclass
class Dataset:
    """A loaded dataset: the feature matrix shared by all actions, and one label column
    per action."""

    features: np.ndarray
    """(episodes, 35100) float32, in the feature module's canonical order."""
    labels: np.ndarray
    """(episodes, actions) bool: True where the action was afforded."""
    episodes: pd.DataFrame
    outcomes: pd.DataFrame
    meta: dict

    @property
    def actions(self) -> list[str]:
        return self.meta["actions"]

    def head(self, n: int) -> Dataset:
        """The first ``n`` episodes: the dataset that the same parameters with
        ``n_episodes: n`` make, since each episode's seed is spawned by its index."""
        total = len(self.features)
        if not 0 < n <= total:
            raise DatasetError(f"head: {n} episodes asked of a dataset of {total}")
        labels = self.labels[:n]
        share = labels.mean(axis=0)
        meta = {
            **self.meta,
            "n_episodes": int(n),
            "afforded_share": {
                a: round(float(s), 4) for a, s in zip(self.actions, share, strict=True)
            },
        }
        return Dataset(
            features=self.features[:n],
            labels=labels,
            episodes=self.episodes.iloc[:n],
            outcomes=self.outcomes.iloc[: n * len(self.actions)],
            meta=meta,
        )


#: meta.json's keys and their types, all read by load_dataset.
_META_KEYS = {
    "format_version": int,
    "fingerprint": str,
    "n_episodes": int,
    "actions": list,
    "headings_deg": list,
}


_KINDS = {int: "an integer", str: "a string", list: "a list"}


def _read_meta(path: Path) -> dict:
    """meta.json as a mapping holding every key load_dataset reads, or one line."""
    meta = read_document(path, DatasetError)
    if not isinstance(meta, dict):
        raise DatasetError(f"{path}: expected a JSON object, got {clip(meta)}")
    for key, kind in _META_KEYS.items():
        value = meta.get(key)
        if not isinstance(value, kind) or isinstance(value, bool):
            raise DatasetError(f"{path}: {key!r} missing or not {_KINDS[kind]}")
    if meta["n_episodes"] < 0:
        raise DatasetError(f"{path}: 'n_episodes' is {meta['n_episodes']}, expected >= 0")
    actions, headings = meta["actions"], meta["headings_deg"]
    if not actions or not all(isinstance(a, str) for a in actions):
        raise DatasetError(f"{path}: 'actions' must be a list of action names")
    if len(headings) != len(actions) or not all(
        isinstance(h, int | float) and not isinstance(h, bool) for h in headings
    ):
        raise DatasetError(f"{path}: 'headings_deg' must be one number per action")
    return meta


def load_dataset(out_dir: str | Path, params: Params, sampler=None) -> Dataset:
    """Load and check a complete dataset made with ``params``' perception settings (and
    with ``sampler``'s scenes, if it was made with a scene sampler)."""
    out_dir = Path(out_dir)
    distance_index, histogram_index = storage_layout(params.scanner, params.features)
    meta_path = out_dir / "meta.json"
    if not meta_path.exists():
        raise DatasetError(
            f"{out_dir}: no complete dataset (meta.json missing); run `traversa generate`"
        )
    meta = _read_meta(meta_path)
    if meta.get("fingerprint") != fingerprint(params, sampler):
        raise DatasetError(
            f"{out_dir}: made with other parameters than the given ones; run `traversa generate`"
        )
    if meta.get("format_version") != FORMAT_VERSION:
        raise DatasetError(
            f"{meta_path}: format version {meta.get('format_version')}, expected {FORMAT_VERSION}"
        )
    arrays = _load_npz(
        out_dir / "features.npz", ("episode", "distance_features", "histogram_features")
    )
    try:
        episodes = pd.read_parquet(out_dir / "episodes.parquet")
        outcomes = pd.read_parquet(out_dir / "outcomes.parquet")
    except Exception as exc:  # pyarrow raises several types for damaged files
        raise DatasetError(
            f"{out_dir}: a parquet file is truncated or corrupt ({type(exc).__name__})"
        ) from None
    n, n_actions = meta["n_episodes"], len(meta["actions"])
    dist, hist = arrays["distance_features"], arrays["histogram_features"]
    if dist.shape != (n, len(distance_index)) or hist.shape != (n, len(histogram_index)):
        raise DatasetError(
            f"{out_dir / 'features.npz'}: shapes {dist.shape} and {hist.shape} do not match "
            f"{n} episodes of {len(distance_index)} + {len(histogram_index)} features"
        )
    if len(episodes) != n or len(outcomes) != n * n_actions:
        raise DatasetError(f"{out_dir}: tables hold {len(episodes)} episodes, meta.json says {n}")
    features = unpack_features(dist, hist, params.scanner, params.features)
    outcomes = outcomes.sort_values(["episode"], kind="stable")
    labels = outcomes["success"].to_numpy(dtype=bool).reshape(n, n_actions)
    return Dataset(
        features=features, labels=labels, episodes=episodes, outcomes=outcomes, meta=meta
    )
