"""scripts/chain_travel.py on a hand-made run folder whose distances are known in closed form."""
import json
import math
import os
import subprocess
import sys

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "scripts", "chain_travel.py")
# A cube's corners (diagonal √3) and a centre vertex: moving only the centre keeps the bounding
# box, so a move Δ is a mean vertex distance of |Δ|/9 at unit diagonal.
CUBE = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]


def write_run(folder, offsets, parents, roots, scales=None):
    os.makedirs(os.path.join(folder, "shapes"))
    with open(os.path.join(folder, "manifest.csv"), "w") as m:
        m.write("id,file,parent,root,round\n")
        for i, (off, p, r) in enumerate(zip(offsets, parents, roots)):
            name = "shapes/%06d.obj" % i
            k = scales[i] if scales else 1.0
            with open(os.path.join(folder, name), "w") as f:
                for v in CUBE + [tuple(0.5 + d for d in off)]:
                    f.write("v %g %g %g\n" % tuple(k * a + 7 * (k - 1) for a in v))
                f.write("f 1 2 3\n")
            m.write("%d,%s,%d,%d,0\n" % (i, name, p, r))


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)


def test_depths_steps_and_straightness_match_closed_form(tmp_path):
    # Centre offsets: landmarks 0 and 1 (0.5 apart in x); 2 = 0 + 0.1x; 3 = 2 + 0.1x (straight);
    # 4 = 2 + 0.1y.
    folder = str(tmp_path / "run")
    write_run(folder, [(0, 0, 0), (0.5, 0, 0), (0.1, 0, 0), (0.2, 0, 0), (0.1, 0.1, 0)],
              [-1, -1, 0, 2, 2], [0, 1, 0, 0, 0])
    out = str(tmp_path / "t.json")
    res = run(folder, "--json", out)
    assert res.returncode == 0, res.stderr
    with open(out) as f:
        t = json.load(f)
    s = 9 * math.sqrt(3)
    d1, d2 = t["by_depth"]
    assert (d1["depth"], d1["shapes"], d2["depth"], d2["shapes"]) == (1, 1, 2, 2)
    assert math.isclose(d1["step"], 0.1 / s, rel_tol=1e-9)
    assert math.isclose(d1["straightness"], 1.0, rel_tol=1e-9)
    assert math.isclose(d2["step"], 0.1 / s, rel_tol=1e-9)
    assert math.isclose(d2["root"], (0.2 + math.sqrt(0.02)) / 2 / s, rel_tol=1e-9)
    assert math.isclose(d2["path"], 0.2 / s, rel_tol=1e-9)
    assert math.isclose(d2["straightness"], (1 + math.sqrt(0.5)) / 2, rel_tol=1e-9)
    assert math.isclose(d2["nearest"], (0.2 + math.sqrt(0.02)) / 2 / s, rel_tol=1e-9)
    assert math.isclose(t["landmark_spacing"], 0.5 / s, rel_tol=1e-9)
    assert t["max_depth"] == 2
    # Novelty of shapes 2, 3, 4: 0.1, 0.2, √0.02 over 9√3.
    assert math.isclose(t["novelty_median"], math.sqrt(0.02) / s, rel_tol=1e-9)
    assert math.isclose(t["novelty_max"], 0.2 / s, rel_tol=1e-9)


def test_a_folder_without_manifest_is_an_error_naming_it(tmp_path):
    res = run(str(tmp_path))
    assert res.returncode != 0
    assert "manifest.csv: not found" in res.stderr


def test_distances_ignore_position_and_scale_as_glass_eval(tmp_path):
    # Shape 2 is landmark 0 scaled by 3 and moved: a zero step after NormalizeEach.
    folder = str(tmp_path / "run")
    write_run(folder, [(0, 0, 0), (0.5, 0, 0), (0, 0, 0)], [-1, -1, 0], [0, 1, 0],
              scales=[1, 1, 3])
    out = str(tmp_path / "t.json")
    assert run(folder, "--json", out).returncode == 0
    with open(out) as f:
        assert json.load(f)["by_depth"][0]["step"] < 1e-12
