"""The verdicts follow the numbers: the same claim holds, holds with a caveat or fails as
the metrics move."""

import pandas as pd

from traversa.reporting import verdicts


def learning_metrics(accuracies, kept):
    return {
        "paper": {
            "accuracy_range": [0.93, 0.951],
            "n_selected_range": [100, 400],
            "max_share_selected": 0.011,
        },
        "actions": [
            {
                "action": f"a{i}",
                "test_accuracy": acc,
                "balanced_accuracy": acc - 0.05,
                "n_selected": k,
                "share_selected": k / 35100,
                "confusion": {"tn": 100, "fp": 30, "fn": 20, "tp": 850},
                "spread": {"n_selected": {"mean": k, "std": 10.0 * i}},
            }
            for i, (acc, k) in enumerate(zip(accuracies, kept, strict=True))
        ],
    }


def verdict_column(text: str) -> list[str]:
    return [line.split(" | ")[-1].rstrip(" |") for line in text.splitlines()[2:]]


def test_learning_verdicts_move_with_the_numbers():
    good = verdicts.learning(learning_metrics([0.94, 0.95, 0.96], [120, 200, 390]))
    first, second = verdict_column(good)
    assert first.startswith("holds, at or above") and "majority answer scores 87.0%" in first
    assert second.startswith("holds;")
    bad = verdicts.learning(learning_metrics([0.90, 0.95, 0.96], [35, 200, 800]))
    first, second = verdict_column(bad)
    assert first.startswith("holds, with a caveat: 1 of 3 actions below 93.0%")
    assert "1 of 3 keep fewer than 100 and 1 of 3 more than 400" in second


def sim_to_real_metrics(training, reality):
    return {
        "fig6": {
            "training": {"accuracy": training},
            "reality": {"accuracy": reality, "majority": 0.6},
        },
        "office": {"training": {"accuracy": 0.9}, "reality": {"accuracy": 0.88, "majority": 0.95}},
        "perception_study": {
            "variants": [
                {"variant": "central", "train_noise_m": 0.0, "fig6_reality_accuracy": 0.55}
            ]
        },
    }


def test_sim_to_real_holds_only_when_the_profile_costs_little():
    assert verdict_column(verdicts.sim_to_real(sim_to_real_metrics(0.97, 0.94)))[0].startswith(
        "holds, with a caveat: in a simulated"
    )
    assert verdict_column(verdicts.sim_to_real(sim_to_real_metrics(0.97, 0.53)))[0].startswith(
        "fails"
    )
    assert "55.0% on the Fig. 6 placements" in verdicts.sim_to_real(sim_to_real_metrics(0.97, 0.9))
    office = verdict_column(verdicts.sim_to_real(sim_to_real_metrics(0.97, 0.94)))[1]
    assert office.startswith("holds, with a caveat: most office placements")


def test_majority_accuracy_is_the_best_constant_answer():
    table = pd.DataFrame(
        {
            "world": ["reality"] * 3,
            "group": ["fig6"] * 3,
            "kind": ["all"] * 3,
            "action": ["forward", "left_20", "all"],
            "afforded_share": [0.9, 0.2, 0.55],
        }
    )
    assert abs(verdicts.majority_accuracy(table, "reality", "fig6") - 0.85) < 1e-12


def test_perception_verdicts_move_with_the_numbers():
    shares = {f"a{i}": 0.8 + 0.01 * i for i in range(7)}
    metrics = {
        "n_features": 35100,
        "n_episodes": 3000,
        "episode": 4,
        "replay_exact": True,
        "afforded_share": shares,
    }
    text = verdicts.perception(metrics)
    features, actions, balance, replay = verdict_column(text)
    assert features == actions == replay == "holds"
    assert balance.startswith("holds, with a caveat") and "80.0%-86.0%" in balance
    assert "80.0%-86.0% afforded over 3000 episodes" in text
    worse = verdicts.perception(
        {**metrics, "n_features": 3510, "replay_exact": False, "afforded_share": {"a": 0.3}}
    )
    features, actions, _, replay = verdict_column(worse)
    assert features.startswith("fails") and actions.startswith("fails")
    assert replay.startswith("fails")
