"""The glass Python module: derivatives against finite differences (with a negative control),
solvers against each other, arrays in and out, and the VAE against `glass sample`'s files."""
import json
import os
import subprocess

import numpy as np
import pytest
import scipy.sparse

import glass


def tube(rings=8, per_ring=6, radius=1.0, length=3.0):
    """A closed-side tube, rings × per_ring vertices (numpy only: the test builds its own mesh)."""
    V, F = [], []
    for r in range(rings):
        for k in range(per_ring):
            a = 2 * np.pi * k / per_ring
            V.append([radius * np.cos(a), radius * np.sin(a), length * r / (rings - 1)])
    for r in range(rings - 1):
        for k in range(per_ring):
            i, j = r * per_ring + k, r * per_ring + (k + 1) % per_ring
            F += [[i, j, j + per_ring], [i, j + per_ring, i + per_ring]]
    return np.array(V, dtype=np.float64), np.array(F, dtype=np.int32)


def bent(V, amount):
    X = V.copy()
    X[:, 0] += amount * X[:, 2] ** 2
    return X


def central_gradient(f, X, h=1e-6):
    g = np.zeros_like(X)
    for i in range(X.shape[0]):
        for c in range(3):
            P, M = X.copy(), X.copy()
            P[i, c] += h
            M[i, c] -= h
            g[i, c] = (f(P) - f(M)) / (2 * h)
    return g


def test_energy_is_zero_at_rest_and_positive_when_bent():
    V, F = tube()
    E = glass.ArapEnergy(V, F)
    assert abs(E.value(V)) < 1e-20
    assert E.value(bent(V, 0.1)) > 0
    assert E.relative_value(bent(V, 0.1)) == pytest.approx(E.value(bent(V, 0.1)) / E.rest_norm)


def test_gradient_matches_finite_differences_and_a_wrong_one_does_not():
    V, F = tube()
    E = glass.ArapEnergy(V, F)
    rng = np.random.default_rng(4)
    X = bent(V, 0.1) + 0.01 * rng.standard_normal(V.shape)
    g, fd = E.gradient(X), central_gradient(E.value, X)
    tol = 1e-6 * np.abs(fd).max()  # h² truncation and rounding of h = 1e-6 central differences
    assert np.abs(g - fd).max() < tol
    # Negative control: a gradient 1% off must fail the same check.
    assert np.abs(1.01 * g - fd).max() > tol


def test_hessian_is_sparse_symmetric_and_the_gradients_derivative():
    V, F = tube()
    E = glass.ArapEnergy(V, F)
    rng = np.random.default_rng(5)
    X = bent(V, 0.1) + 0.01 * rng.standard_normal(V.shape)
    H = E.hessian(X)
    assert scipy.sparse.issparse(H) and H.shape == (3 * len(V), 3 * len(V))
    assert abs(H - H.T).max() < 1e-12 * abs(H).max()
    d = rng.standard_normal(V.shape)
    h = 1e-6
    fd = (E.gradient(X + h * d) - E.gradient(X - h * d)).reshape(-1) / (2 * h)
    Hd = H @ d.reshape(-1)  # dof 3i+c, the row-major flattening of #V×3
    assert np.abs(Hd - fd).max() < 1e-5 * np.abs(fd).max()


def test_ceres_rejects_an_unknown_formulation():
    V, F = tube()
    with pytest.raises(ValueError, match="formulation"):
        glass.ceres(V, F, [0], V[[0]], V, formulation="mixed")
    with pytest.raises(ValueError, match="model"):
        glass.ceres(V, F, [0], V[[0]], V, formulation="reduced", model="exact")


def test_solvers_reach_the_same_minimum():
    V, F = tube()
    per_ring = 6
    fixed = list(range(per_ring)) + list(range(len(V) - per_ring, len(V)))
    targets = V[fixed].copy()
    targets[per_ring:, 0] += 0.5  # the far ring moves sideways
    X0 = V.copy()
    X0[fixed] = targets
    X_lg, r_lg = glass.local_global(V, F, fixed, targets, X0, tol=1e-10, anderson_depth=5)
    X_n, r_n = glass.newton(V, F, fixed, targets, X0, tol=1e-10)
    X_c, r_c = glass.ceres(V, F, fixed, targets, X0)
    X_r, r_r = glass.ceres(V, F, fixed, targets, X0, formulation="reduced", warmup=0,
                           max_iters=1000, tol=1e-9)
    assert r_lg["ok"] and r_n["ok"] and r_r["ok"], (r_lg, r_n, r_r)
    assert r_r["relative_gradient"] < 1e-9
    assert r_r["energy"] == pytest.approx(r_n["energy"], rel=1e-8)
    X_g, r_g = glass.ceres(V, F, fixed, targets, X0, formulation="reduced", warmup=0,
                           max_iters=1000, tol=1e-9, model="gauss-newton")
    assert r_g["ok"] and r_g["relative_gradient"] < 1e-9, r_g
    assert r_g["energy"] == pytest.approx(r_n["energy"], rel=1e-8)
    assert r_n["relative_gradient"] < 1e-10
    # Equal energies to the precision a relative gradient of 1e-10 leaves (quadratic in it).
    assert r_lg["energy"] == pytest.approx(r_n["energy"], rel=1e-8)
    assert r_c["energy"] == pytest.approx(r_n["energy"], rel=1e-6)
    np.testing.assert_allclose(X_lg[fixed], targets, atol=1e-12)
    E = glass.ArapEnergy(V, F)
    assert E.value(X_n) == pytest.approx(r_n["energy"], rel=1e-12)


def test_projection_lands_within_tau_and_rejects_far_candidates():
    V, F = tube()
    rng = np.random.default_rng(6)
    candidate = V + 0.02 * rng.standard_normal(V.shape)
    X, r = glass.project(V, F, candidate, tol=1e-5, reject=1.0)
    assert r["outcome"] == "projected", r
    assert glass.ArapEnergy(V, F).relative_value(X) <= 1e-5 * (1 + 1e-6)
    _, far = glass.project(V, F, bent(V, 2.0), tol=1e-5, reject=1e-3)
    assert far["outcome"] == "rejected"


def test_bad_input_raises_with_glass_messages(tmp_path):
    with pytest.raises(OSError, match="nope.obj"):
        glass.read_mesh(str(tmp_path / "nope.obj"))
    V, F = tube()
    with pytest.raises(ValueError, match="weight type 'bogus'"):
        glass.ArapEnergy(V, F, weights="bogus")
    with pytest.raises(ValueError):
        glass.local_global(V, F, [len(V) + 5], V[:1], V)


def test_bad_meshes_and_sizes_raise_instead_of_reading_past_the_arrays(tmp_path):
    # Each of these read out of bounds (a segfault) before the module checked them.
    V, F = tube()
    for bad_F in (F + len(V), F - 1):
        with pytest.raises(ValueError, match="face index is out of range"):
            glass.ArapEnergy(V, bad_F)
        for solve in (glass.local_global, glass.newton, glass.ceres):
            with pytest.raises(ValueError, match="face index is out of range"):
                solve(V, bad_F, [0], V[:1], V)
        with pytest.raises(ValueError, match="out of range"):
            glass.decimate(V, bad_F, 20)
        with pytest.raises(ValueError, match="out of range"):
            glass.write_mesh(str(tmp_path / "bad.obj"), V, bad_F)
        with pytest.raises(ValueError, match="out of range"):
            glass.write_npz(str(tmp_path / "bad.npz"), V[None], bad_F)
    assert not (tmp_path / "bad.obj").exists() and not (tmp_path / "bad.npz").exists()
    with pytest.raises(ValueError, match="NaN or Inf"):
        glass.ArapEnergy(np.full_like(V, np.nan), F)
    with pytest.raises(ValueError, match="no faces"):
        glass.ArapEnergy(V, np.zeros((0, 3), dtype=np.int32))
    # Options out of range come back as a failed report before any work.
    _, report = glass.local_global(V, F, [0], V[:1], V, anderson_depth=10**6)
    assert not report["ok"] and "anderson_depth = 1000000" in report["message"]
    _, report = glass.newton(V, F, [0], V[:1], V, max_iters=-1)
    assert not report["ok"] and "max_iterations must be >= 0" in report["message"]
    E = glass.ArapEnergy(V, F)
    for method in (E.value, E.relative_value, E.gradient, E.hessian):
        with pytest.raises(ValueError, match=f"X has 5 rows, the mesh {len(V)} vertices"):
            method(V[:5])


def test_mesh_dataset_and_npz_round_trip(tmp_path):
    V, F = tube()
    poses = np.stack([bent(V, a) for a in (0.0, 0.1, 0.2)])
    for k, P in enumerate(poses):
        glass.write_mesh(str(tmp_path / f"{k}.obj"), P, F)
    V1, F1 = glass.read_mesh(str(tmp_path / "1.obj"))
    np.testing.assert_array_equal(V1, poses[1])  # lossless writer
    np.testing.assert_array_equal(F1, F)
    loaded, F2, files = glass.load_dataset(str(tmp_path))
    assert loaded.shape == (3, len(V), 3) and len(files) == 3
    np.testing.assert_array_equal(loaded, poses)
    glass.write_npz(str(tmp_path / "s.npz"), poses, F)
    d = np.load(str(tmp_path / "s.npz"))
    np.testing.assert_array_equal(d["shapes"], poses)
    np.testing.assert_array_equal(d["faces"], F)
    assert list(d["ids"]) == [0, 1, 2]


def test_decimate_then_transfer_returns_close_to_the_pose():
    V, F = tube(rings=16, per_ring=12)
    Vl, Fl, to_original = glass.decimate(V, F, 100)
    assert len(Vl) == 100 and len(to_original) == 100
    np.testing.assert_array_equal(Vl, V[to_original])
    pose = bent(V, 0.05)
    high = glass.transfer(V, F, to_original, Fl, pose[to_original][None])
    assert high.shape == (1, len(V), 3)
    np.testing.assert_allclose(high[0][to_original], pose[to_original], atol=1e-9)
    assert np.abs(high[0] - pose).max() < 0.05 * np.ptp(V, axis=0).max()


def test_vae_decode_equals_glass_sample_files(tmp_path):
    binary = os.environ.get("GLASS_BINARY")
    assert binary, "GLASS_BINARY (set by ctest) names the glass executable"
    V, F = tube()
    for k, a in enumerate((0.0, 0.05, 0.1, 0.15, 0.2)):
        glass.write_mesh(str(tmp_path / f"{k}.obj"), bent(V, a), F)
    config = tmp_path / "c.json"
    config.write_text(json.dumps({
        "vae": {"latent_dim": 4, "encoder_hidden": [16], "decoder_hidden": [16, 32]},
        "train": {"epochs": 3, "batch_size": 2, "seed": 1}}))
    model = str(tmp_path / "m.vae")
    run = lambda *a: subprocess.run([binary, *a], check=True, capture_output=True)
    run("train", "--data", str(tmp_path), "--out", model, "--config", str(config), "--threads", "1")
    out = tmp_path / "samples"
    run("sample", "--model", model, "--count", "3", "--seed", "7", "--scale", "0.5", "--out",
        str(out), "--npz", "--threads", "1")
    vae = glass.ShapeVae.load(model)
    assert vae.latent_dim == 4 and vae.num_vertices == len(V)
    np.testing.assert_array_equal(vae.faces, F)
    Z = vae.sample_codes(3, seed=7, scale=0.5)
    decoded = vae.decode(Z)
    files = np.load(str(out / "shapes.npz"))["shapes"]
    # Another process may take another GEMM kernel path: equal to float32 rounding.
    assert np.abs(decoded - files).max() < 1e-5 * np.abs(files).max()
    codes = np.loadtxt(str(out / "codes.csv"), delimiter=",", skiprows=1, usecols=range(1, 5))
    np.testing.assert_allclose(codes, Z, rtol=0, atol=0)
    assert vae.encode(decoded).shape == (3, 4)
    H = vae.latent_hessian(Z[0])
    assert H.shape == (4, 4) and np.allclose(H, H.T, atol=1e-12 * np.abs(H).max())
    with pytest.raises(ValueError, match="K = 4"):
        vae.latent_hessian(np.zeros(3))
    with pytest.raises(ValueError, match="Z has 3 columns, K = 4"):
        vae.decode(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="NaN or Inf"):
        vae.decode(np.full((1, 4), np.nan))
