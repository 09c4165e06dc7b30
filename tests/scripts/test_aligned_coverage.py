"""scripts/aligned_coverage.py: a split's two rows, each ÷ its own alignment's Vanilla VAE."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
from aligned_coverage import METHODS, generated_of, rows  # noqa: E402


def test_ratios_to_each_alignments_own_vanilla_and_the_gain_over_the_landmarks():
    none = {m: 0.1 for m, _ in METHODS}
    none.update(vanilla=0.2, landmarks=0.1, glass=0.09, limp=None)
    rigid = dict(none, vanilla=0.1, landmarks=0.08, glass=0.06)
    raw, aligned = rows("Lions-5", {"none": none, "rigid": rigid})
    assert raw == ("| Lions-5 | as normalised (the tables') | 1.00 | 0.50 | 0.50 | 0.50 | — | "
                   "0.50 | 0.45 | 0.09 | 10.0% |")
    assert aligned.startswith("| Lions-5 | rigidly aligned | 1.00 | 0.80 | 1.00 |")
    assert aligned.endswith("| 0.60 | 0.06 | 25.0% |")


def test_each_method_folder_gives_its_generated_set(tmp_path):
    compare = str(tmp_path)
    for method in ("glass/run", "vanilla"):
        os.makedirs(os.path.join(compare, "methods", method))
    open(os.path.join(compare, "methods", "glass", "run", "glass-folder"), "w").close()
    open(os.path.join(compare, "methods", "vanilla", "model.vae"), "w").close()
    assert generated_of(compare, "glass") == os.path.join(compare, "methods", "glass", "run",
                                                      "shapes")
    assert generated_of(compare, "vanilla") == os.path.join(compare, "methods", "vanilla",
                                                            "model.vae")
    assert generated_of(compare, "landmarks") == os.path.join(compare, "landmarks")
    assert generated_of(compare, "limp") is None  # not run: no folder
