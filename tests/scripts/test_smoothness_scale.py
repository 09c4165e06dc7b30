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


def test_ratios_to_each_scales_own_vanilla_glass_over_the_holdout_and_the_extents():
    def sets(values, extents=None):
        out = {}
        for m, _ in METHODS:
            v = values.get(m, 30.0)
            if v is None:
                out[m] = None
                continue
            out[m] = {"generation_smoothness": v}
            if extents:
                out[m].update(extent_mean=extents.get(m, 1.5), extent_min=1.0)
        return out
    diagonal = sets(dict(vanilla=40.0, landmarks=28.0, holdout=24.0, glass=32.0, limp=None),
                    dict(vanilla=0.8, holdout=1.1))
    area = sets(dict(vanilla=50.0, landmarks=20.0, holdout=20.0, glass=25.0, interp=20.0,
                     **{"interp-energy": 20.0, "arap-interp": 20.0}, limp=None))
    paper, free, mean, least = rows("Cats-5", {"diagonal": diagonal, "area": area})
    assert paper == ("| Cats-5 | unit diagonal (the tables') | 1.000 | 0.700 | 0.600 | 0.750 | "
                     "0.750 | — | 0.750 | 0.800 | 1.333 |")
    assert free == ("| Cats-5 | unit area (scale-free) | 1.000 | 0.400 | 0.400 | 0.400 | 0.400 | "
                    "— | 0.400 | 0.500 | 1.250 |")
    assert mean == ("| Cats-5 | extent, mean | 0.800 | 1.500 | 1.100 | 1.500 | 1.500 | — | 1.500 | "
                    "1.500 | — |")
    assert least.startswith("| Cats-5 | extent, most compact | 1.000 | 1.000 |")
