"""scripts/seed_spread.py on hand-made compare and sweep folders with closed-form scores."""
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
import seed_spread  # noqa: E402


def write(path, obj):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(obj, f)


def folders(tmp_path):
    compare, sweep = str(tmp_path / "compare"), str(tmp_path / "sweep")
    write(f"{compare}/Horses-3/methods/vanilla/metrics.json",
          {"coverage": 0.10, "generation_smoothness": 200.0, "landmarks_coverage": 0.12})
    # Seed 0 from the compare (no sweep run of it), seeds 1 and 2 from the sweep.
    write(f"{compare}/Horses-3/methods/glass/metrics.json",
          {"coverage": 0.08, "generation_smoothness": 140.0, "landmarks_coverage": 0.10})
    write(f"{sweep}/Horses-3-c1-s1-t.eval.json",
          {"coverage": 0.09, "generation_smoothness": 160.0, "landmarks_coverage": 0.10})
    write(f"{sweep}/Horses-3-c1-s2-t.eval.json",
          {"coverage": 0.07, "generation_smoothness": 150.0, "landmarks_coverage": 0.10})
    return compare, sweep


def test_means_spreads_and_targets_met_per_seed(tmp_path):
    compare, sweep = folders(tmp_path)
    r = seed_spread.split_row(compare, sweep, "Horses-3", [0, 1, 2], "t")
    assert r["coverage"] == [0.08, 0.09, 0.07]
    m, sd = r["coverage_mean_sd"]
    assert abs(m - 0.08) < 1e-15 and abs(sd - 0.01) < 1e-15  # sample sd of 0.08 ± 0.01
    assert [round(g, 12) for g in r["below_landmarks"]] == [0.2, 0.1, 0.3]
    assert abs(r["coverage_vs_vanilla_mean"] - 0.8) < 1e-12
    assert abs(r["smoothness_vs_vanilla_mean"] - 0.75) < 1e-12
    # ÷ Vanilla 0.8, 0.9, 0.7; below the landmarks 20%, 10%, 30%; smoothness 0.7, 0.8, 0.75.
    assert r["seeds_meeting"] == {"coverage": 2, "below_landmarks": 2, "smoothness": 2}


def test_the_sweeps_seed_zero_run_is_preferred_to_the_compares(tmp_path):
    compare, sweep = folders(tmp_path)
    write(f"{sweep}/Horses-3-c1-t.eval.json",
          {"coverage": 0.05, "generation_smoothness": 100.0, "landmarks_coverage": 0.10})
    assert seed_spread.split_row(compare, sweep, "Horses-3", [0], "t")["coverage"] == [0.05]


def test_the_given_landmarks_row_of_the_compare_is_the_basis_of_the_gain(tmp_path):
    # A mirror run's own landmarks_coverage counts its mirror images; the compare's landmarks
    # row is the given landmarks alone.
    compare, sweep = folders(tmp_path)
    write(f"{compare}/Horses-3/methods/landmarks/metrics.json", {"coverage": 0.125})
    r = seed_spread.split_row(compare, sweep, "Horses-3", [0, 1, 2], "t")
    assert [round(g, 12) for g in r["below_landmarks"]] == [0.36, 0.28, 0.44]


def test_a_missing_seed_is_an_error_naming_the_file(tmp_path, capsys):
    compare, sweep = folders(tmp_path)
    assert seed_spread.main([compare, sweep, "--tag", "t", "--seeds", "0", "3",
                             "--splits", "Horses-3"]) == 1
    assert "Horses-3-c1-s3-t.eval.json not found" in capsys.readouterr().err


def test_the_table_has_one_row_per_split(tmp_path, capsys):
    compare, sweep = folders(tmp_path)
    out = str(tmp_path / "rows.json")
    assert seed_spread.main([compare, sweep, "--tag", "t", "--splits", "Horses-3",
                             "--json", out]) == 0
    lines = [l for l in capsys.readouterr().out.splitlines() if l.startswith("| Horses-3")]
    assert len(lines) == 1 and "0.08000 ± 0.01000" in lines[0] and "2/3, 2/3, 2/3" in lines[0]
    assert json.load(open(out))[0]["split"] == "Horses-3"
