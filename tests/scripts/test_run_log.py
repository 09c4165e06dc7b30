"""scripts/run_log.py: glass's duration format and a resumed run's summed wall time."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
from run_log import seconds, wall_seconds  # noqa: E402


def test_durations_as_glass_writes_them():
    assert seconds("1.4s") == 1.4
    assert seconds("5m34s") == 334
    assert seconds("1h02m") == 3720


def test_every_invocation_of_a_resumed_run_is_summed():
    log = ("round 0 trained 400 epochs in 5.6s: reconstruction 1.33e-04\n"
           "done: 200 shapes in out/a/shapes, 1m02s this invocation\n"
           "round 6 (final): 0 of 5 landmarks worse\n"
           "done: 200 shapes in out/a/shapes, 0.9s this invocation\n")
    assert abs(wall_seconds(log) - 62.9) < 1e-12
    assert wall_seconds("round 0 trained 400 epochs in 5.6s\n") == 0
