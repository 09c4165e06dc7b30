#!/bin/sh
# CI check of notebooks/: a tiny glass augment run and a tiny glass compare, every notebook
# executed headless on them (a failing cell fails the test), every figure checked to be a real
# picture (size, distinct colours, drawn pixels).  usage: test_notebooks.sh GLASS_BINARY
set -eu
GLASS=$1
export GLASS
ROOT=$(cd "$(dirname "$0")/.." && pwd)
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$GLASS" augment --out "$TMP/run" --target 30 --first-epochs 80 --max-round-steps 30 \
  --threads 1 > "$TMP/augment.log" 2>&1 || { cat "$TMP/augment.log"; exit 1; }
ls "$TMP/run/shapes/000000.obj" "$TMP/run/shapes/000001.obj" "$TMP/run/shapes/000002.obj" > "$TMP/landmarks.txt"
ls "$TMP/run/shapes/000003.obj" "$TMP/run/shapes/000004.obj" > "$TMP/holdout.txt"
"$GLASS" compare --data "$TMP/landmarks.txt" --holdout "$TMP/holdout.txt" --out "$TMP/compare" \
  --methods vanilla,interp,glass --latent 8 --first-epochs 40 --max-round-steps 10 \
  --max-rounds 1 --target 8 --augmented-steps 20 --samples 20 --threads 1 \
  > "$TMP/compare.log" 2>&1 || { cat "$TMP/compare.log"; exit 1; }
"$ROOT/notebooks/render.sh" "$TMP/run" "$TMP/compare"
F=$TMP/run/figures
for png in latent_map latent_rounds shape_map shape_rounds gallery interpolation metrics_rounds metrics_compare; do
  [ -f "$F/$png.png" ] || { echo "test_notebooks: $png.png was not written" >&2; exit 1; }
done
PY=${PYTHON:-/usr/bin/python3}
"$PY" "$ROOT/notebooks/check_png.py" "$F"/*.png
# The check can fail: a plot of one black line, a blank page and a non-PNG are rejected.
"$PY" -c "
import matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot as plt
plt.figure(figsize=(4, 4)); plt.plot([0, 1], [0, 1], 'k-'); plt.savefig('$TMP/line.png')
plt.figure(figsize=(4, 4)); plt.axis('off'); plt.savefig('$TMP/blank.png')"
echo "not a picture" > "$TMP/text.png"
for bad in line blank text; do
  if "$PY" "$ROOT/notebooks/check_png.py" "$TMP/$bad.png" > /dev/null 2>&1; then
    echo "test_notebooks: check_png.py accepted $bad.png" >&2
    exit 1
  fi
done
for nb in latent_map gallery interpolation metrics; do
  [ -f "$F/$nb.ipynb" ] || { echo "test_notebooks: no executed $nb.ipynb" >&2; exit 1; }
done
# The executed notebooks keep their figures inline (image/png outputs), one per figure written.
"$PY" -c "
import json, sys
want = {'latent_map': 4, 'gallery': 1, 'interpolation': 1, 'metrics': 2}
for nb, n in want.items():
    cells = json.load(open('$F/' + nb + '.ipynb'))['cells']
    images = sum('image/png' in o.get('data', {}) for c in cells for o in c.get('outputs', []))
    if images < n:
        sys.exit(f'test_notebooks: {nb}.ipynb keeps {images} inline images, expected {n}')
"
# The camera keeps the data's up axis: a four-legged box, long along z, legs down (-y), is drawn
# with +y up (the legs at the bottom) even though its smallest principal axis is x; GLASS_UP flips it.
cd "$ROOT/notebooks" && "$PY" -c "
import numpy as np, glassviz as gv
g = np.random.default_rng(0)
body = g.uniform([-0.3, 0.0, -1.0], [0.3, 0.5, 1.0], (400, 3))
legs = np.concatenate([g.uniform([x - 0.05, -0.8, z - 0.05], [x + 0.05, 0.0, z + 0.05], (50, 3))
                       for x in (-0.2, 0.2) for z in (-0.8, 0.8)])
V = np.concatenate([body, legs])
cam = gv.Camera(V)
assert cam.up @ [0, 1, 0] > 0.99, cam.up
assert abs(cam.view @ [1, 0, 0]) > 0.99, cam.view
assert np.allclose(np.cross(cam.right, cam.up), cam.view)
assert gv.Camera(V, up='-y').up @ [0, 1, 0] < -0.99
feet = V[:, 1] < -0.7
assert (V[feet] @ cam.up).max() < (V[~feet] @ cam.up).min(), 'legs not at the bottom'
"
echo "test_notebooks: 4 notebooks executed with inline figures, 6 figures checked, camera up kept"
