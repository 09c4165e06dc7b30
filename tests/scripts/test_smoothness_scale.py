"""scripts/smoothness_scale.py: a split's rows at both scales, the holdout's column, the extent."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
from smoothness_scale import METHODS, generated_set, rows  # noqa: E402


def test_the_holdout_sits_after_the_landmarks_and_is_the_compares_holdout_folder(tmp_path):
    assert [m for m, _ in METHODS][:3] == ["vanilla", "landmarks", "holdout"]
    assert generated_set(str(tmp_path), "holdout") == os.path.join(str(tmp_path), "holdout")
    assert generated_set(str(tmp_path), "landmarks") == os.path.join(str(tmp_path), "landmarks")
    assert generated_set(str(tmp_path), "glass") is None  # not run


def test_ratios_to_each_scales_own_vanilla_glass_over_the_holdout_and_the_extent():
    diagonal = {m: 30.0 for m, _ in METHODS}
    diagonal.update(vanilla=40.0, landmarks=28.0, holdout=24.0, glass=32.0, limp=None)
    area = {m: 20.0 for m, _ in METHODS}
    area.update(vanilla=50.0, landmarks=20.0, holdout=20.0, glass=25.0, limp=None)
    paper, free, extent = rows("Cats-5", {"diagonal": diagonal, "area": area})
    assert paper == ("| Cats-5 | unit diagonal (the tables') | 1.000 | 0.700 | 0.600 | 0.750 | "
                     "0.750 | — | 0.750 | 0.800 | 1.333 |")
    assert free == ("| Cats-5 | unit area (scale-free) | 1.000 | 0.400 | 0.400 | 0.400 | 0.400 | "
                    "— | 0.400 | 0.500 | 1.250 |")
    assert extent == ("| Cats-5 | extent (diagonal ÷ area values) | 0.800 | 1.400 | 1.200 | "
                      "1.500 | 1.500 | — | 1.500 | 1.280 | — |")
