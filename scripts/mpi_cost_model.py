#!/usr/bin/env python3
"""Cost model of `mpirun glass augment` at scale (issue 18), from bench_mpi's measured parts.

    build/bench/bench_mpi --benchmark_format=json > bench1.json
    mpirun -np 2 build/bench/bench_mpi --benchmark_format=json > bench2.json
    python3 scripts/mpi_cost_model.py bench1.json bench2.json [--ranks 64] [--shapes 100000]

Measured (this machine, one thread per rank, 7000 vertices): a seed's exploration, MMR's cost per
set shape, rank 0's shape write, a training step's compute, its fixed-point conversions and the
gradient's size; from the 2-rank run, how well a step's compute splits into shards. Assumed (flags):
the network (ring all-reduce at --bandwidth GB/s per link, --latency µs per message), the
doubling rounds of glass augment (5 landmarks, every shape explored once per round, all accepted),
max_round_steps 600 per round (at least one epoch) and a final training of --final-epochs epochs of batch 16.
Prints per round: seeds, exploration (spread compute, rank 0's serial commits, shape broadcast),
training (steps x step time), and the totals with where the time goes.
"""
import argparse
import json
import math


def load(path):
    with open(path) as f:
        text = f.read()
    start = text.index("{")  # mpirun may prefix lines
    return {b["name"]: b for b in json.loads(text[start:])["benchmarks"]}


def find(bench, prefix):
    for name, b in bench.items():
        if name.startswith(prefix):
            return b
    raise SystemExit(f"mpi_cost_model: no benchmark {prefix!r} in the input")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("one", help="bench_mpi JSON, 1 rank")
    ap.add_argument("two", help="bench_mpi JSON, 2 ranks")
    ap.add_argument("--ranks", type=int, default=64)
    ap.add_argument("--shapes", type=int, default=100000)
    ap.add_argument("--landmarks", type=int, default=5)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--round-steps", type=int, default=600)
    ap.add_argument("--final-epochs", type=int, default=40)
    ap.add_argument("--bandwidth", type=float, default=12.5, help="GB/s per link (HDR100 IB)")
    ap.add_argument("--latency", type=float, default=2.0, help="µs per message")
    a = ap.parse_args()
    one, two = load(a.one), load(a.two)
    V = 7000
    ms = 1e-3

    seed = 1.0 / find(one, f"BM_ExploreBlock/{V}")["seeds_per_s"]
    mmr = find(one, f"BM_MmrAgainstSet/{V}/2000")
    mmr_per_shape = mmr["real_time"] * ms / 2000.0
    commit = find(one, f"BM_CommitShape/{V}")["real_time"] * ms
    step1 = find(one, f"BM_ShardedStep/{V}/1")
    step2 = find(two, f"BM_ShardedStep/{V}/1")
    weights = step1["weights"]
    payload = 8.0 * weights  # bytes: one int64 per weight (the exact sum)
    fixed = step1["fixed_point_ms"] * ms
    compute1 = step1["real_time"] * ms - fixed - step1["allreduce_ms"] * ms
    compute2 = step2["real_time"] * ms - step2["fixed_point_ms"] * ms - step2["allreduce_ms"] * ms
    # Shard efficiency from 2 ranks: the compute of half a batch over half the full batch's.
    efficiency = min(1.0, (compute1 / 2.0) / compute2) if compute2 > 0 else 1.0
    R = a.ranks
    S = min(R, a.batch)  # shards that have rows: a batch of 16 has 16
    bw = a.bandwidth * 1e9
    lat = a.latency * 1e-6
    allreduce = 2.0 * (R - 1) / R * payload / bw + 2.0 * math.log2(R) * lat
    shard = compute1 / (S * (efficiency if S > 1 else 1.0))
    step = shard + fixed + allreduce
    shape_bytes = 8.0 * 3 * V

    print(f"measured at {V} vertices, 1 thread per rank: seed {seed:.3f} s, MMR {mmr_per_shape*1e6:.1f} µs "
          f"per set shape, rank 0's shape write {commit*1e3:.1f} ms, step compute {compute1*1e3:.0f} ms "
          f"(2-shard efficiency {efficiency:.2f}), fixed point {fixed*1e3:.1f} ms, "
          f"{weights/1e6:.1f} M weights ({payload/1e6:.0f} MB all-reduced per step)")
    print(f"model: {a.shapes} shapes, {R} ranks, {S} training shards; all-reduce {allreduce*1e3:.1f} ms "
          f"at {a.bandwidth} GB/s, step {step*1e3:.0f} ms (1 rank: {(compute1+fixed)*1e3:.0f} ms)\n")
    print("| round | set at start | seeds | exploration: spread compute / MMR / rank-0 writes / broadcast | training steps x step | round |")
    print("|---|---|---|---|---|---|")
    n, r = a.landmarks, 0
    tot = dict(compute=0.0, mmr=0.0, commit=0.0, bcast=0.0, train=0.0)
    while True:
        r += 1
        seeds = min(n, a.shapes - n)
        compute = seeds * seed / R
        mmr_t = seeds * mmr_per_shape * n / R
        commits = seeds * commit
        bcast = n * shape_bytes / bw  # the shapes a round's order sends (pipelined broadcast)
        final = n + seeds >= a.shapes
        per_epoch = math.ceil((n + seeds) / a.batch)
        # glass augment: train.epochs (300) capped at max_round_steps, at least one epoch.
        epochs = a.final_epochs if final else max(1, min(300, a.round_steps // per_epoch))
        steps = epochs * per_epoch
        train = steps * step
        for k, v in (("compute", compute), ("mmr", mmr_t), ("commit", commits), ("bcast", bcast), ("train", train)):
            tot[k] += v
        print(f"| {r} | {n} | {seeds} | {compute:.1f} / {mmr_t:.1f} / {commits:.1f} / {bcast:.1f} s | "
              f"{steps}{' (final)' if final else ''} x {step*1e3:.0f} ms = {train:.0f} s | "
              f"{compute+mmr_t+commits+bcast+train:.0f} s |")
        n += seeds
        if final:
            break
    total = sum(tot.values())
    print(f"\ntotal {total/3600:.1f} h: " + ", ".join(
        f"{k} {v/3600:.2f} h ({100*v/total:.0f}%)" for k, v in tot.items()))
    per_rank_gb = a.shapes * shape_bytes * 2 / 1e9
    print(f"memory per rank at the end: the set and its MMR copy, {per_rank_gb:.1f} GB")


if __name__ == "__main__":
    main()
