#!/usr/bin/python3
"""How much better than random can any choice of measurement poses be for the nonparametric GP?

An upper bound measured with an oracle (issue 12, docs/reproduction.md). For one scenario and
seed, a scenario's simulated arm (`twincal.SimulatedArm`, the same twin `twincal run` builds
for that seed) gives the true residual everywhere. Two selections then run side by side with
the same model, one GP per position output (isotropic squared-exponential kernel plus white
noise, hyperparameters fitted by marginal likelihood with scikit-learn on the scenario's
refit schedule, lengthscale within [0.3, 100] rad as in twincal):

  random  the first of C candidates drawn from the untaken pool;
  oracle  the candidate among the same C whose true residual, once conditioned on, most
          lowers the position RMS over a reference set of configurations (drawn like the
          hold-out set, disjoint from it). It knows the answer at every candidate and on the
          reference set, so no strategy that does not know them can beat it by much: it is a
          greedy approximation of the best design for this model.

Both are scored on the same hold-out set. The pool, the reference set and the hold-out set are
random configurations in the pool box (the joint ranges times calibrator.pool.range_fraction
about their middles, as twincal's pool and hold-out set are), drawn independently.
Units: m and rad; the printed errors are position RMS in mm.

Usage: PYTHONPATH=build/python /usr/bin/python3 scripts/selection_bound.py SCENARIO
       [--seeds 10] [--first-seed 1] [--budget 300] [--candidates 64] [--pool 4000] [--json OUT]
       PYTHONPATH=build/python /usr/bin/python3 scripts/selection_bound.py SCENARIO --merge A.json B.json
"""
import argparse
import json
import sys

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.stats import qmc
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

import twincal

LENGTHSCALE_BOUNDS = (0.3, 100.0)  # rad, twincal's residual floor (calib/residual_model.h)
NOISE_FLOOR = 1e-10  # normalised noise variance, lower bound of the fit


def position_residual(arm, robot, Q):
    """True position residual p_meas_tool - p_nominal_tool (m), one row per configuration."""
    return np.array([arm.true_pose(q)[:3, 3] - robot.fk(q)[:3, 3] for q in Q])


def sq_exp(A, B, lengthscale, signal_var):
    d2 = ((A[:, None, :] - B[None, :, :]) ** 2).sum(-1)
    return signal_var * np.exp(-0.5 * d2 / lengthscale**2)


class PositionGp:
    """Three independent GPs on normalised outputs; hyperparameters set by fit()."""

    def __init__(self):
        self.hyper = None  # per output: (lengthscale, signal_var, noise_var), normalised units
        self.mean = np.zeros(3)
        self.scale = np.ones(3)

    def fit(self, X, Y, seed):
        self.mean, self.scale = Y.mean(0), Y.std(0) + 1e-12
        Z = (Y - self.mean) / self.scale
        old = self.hyper
        self.hyper = []
        for o in range(3):
            ls, sv, nv = old[o] if old else (1.0, 1.0, 1e-4)
            kernel = ConstantKernel(sv, (1e-4, 1e4)) * RBF(ls, LENGTHSCALE_BOUNDS) + WhiteKernel(
                max(nv, NOISE_FLOOR), (NOISE_FLOOR, 1.0))
            gp = GaussianProcessRegressor(kernel, normalize_y=False, n_restarts_optimizer=2,
                                          random_state=seed).fit(X, Z[:, o])
            k = gp.kernel_
            self.hyper.append((k.k1.k2.length_scale, k.k1.k1.constant_value, k.k2.noise_level))

    def posterior(self, X, Y, T, C):
        """Per output: mean at T, and what conditioning on one candidate of C does.

        Returns lists over outputs of (mu_T (R), k_TC (R x C) posterior cross-covariance,
        mu_C (C), s2_C (C) posterior variance plus noise), in normalised units.
        """
        out = []
        Z = (Y - self.mean) / self.scale if len(X) else np.zeros((0, 3))
        for o, (ls, sv, nv) in enumerate(self.hyper):
            if len(X) == 0:
                mu_T, mu_C = np.zeros(len(T)), np.zeros(len(C))
                k_TC = sq_exp(T, C, ls, sv)
                s2 = np.full(len(C), sv + nv)
            else:
                K = sq_exp(X, X, ls, sv) + nv * np.eye(len(X))
                f = cho_factor(K, lower=True)
                K_XT, K_XC = sq_exp(X, T, ls, sv), sq_exp(X, C, ls, sv)
                a = cho_solve(f, Z[:, o])
                mu_T, mu_C = K_XT.T @ a, K_XC.T @ a
                V_C = cho_solve(f, K_XC)
                k_TC = sq_exp(T, C, ls, sv) - K_XT.T @ V_C
                s2 = sv + nv - (K_XC * V_C).sum(0)
            out.append((mu_T, k_TC, mu_C, s2))
        return out

    def predict(self, X, Y, T):
        post = self.posterior(X, Y, T, T[:1])
        return np.stack([p[0] for p in post], 1) * self.scale + self.mean


def run(arm, robot, pool, pool_truth, ref, ref_truth, hold, hold_truth, strategy, args, seed):
    rng = np.random.default_rng(seed)
    taken = np.zeros(len(pool), bool)
    X, Y = np.zeros((0, robot.num_joints)), np.zeros((0, 3))
    gp = PositionGp()
    gp.hyper = [(1.0, 1.0, 1e-4)] * 3
    gp.scale = ref_truth.std(0) + 1e-12  # before data: a prior scale of the residual
    curve = []
    for n in range(args.budget + 1):
        if n > 0 and n % args.every == 0 or n == args.budget:
            err = hold_truth - gp.predict(X, Y, hold)
            curve.append((n, float(np.sqrt((err**2).sum(1).mean()))))
        if n == args.budget:
            break
        cand = rng.choice(np.flatnonzero(~taken), args.candidates, replace=False)
        if strategy == "random":
            pick = cand[0]
        else:
            post = gp.posterior(X, Y, ref, pool[cand])
            sse = np.zeros(len(cand))
            for o, (mu_T, k_TC, mu_C, s2) in enumerate(post):
                z_C = (pool_truth[cand, o] - gp.mean[o]) / gp.scale[o]
                mu_new = mu_T[:, None] + k_TC * ((z_C - mu_C) / s2)[None, :]
                target = ((ref_truth[:, o] - gp.mean[o]) / gp.scale[o])[:, None]
                sse += (gp.scale[o] ** 2) * ((target - mu_new) ** 2).sum(0)
            pick = cand[int(np.argmin(sse))]
        taken[pick] = True
        X = np.vstack([X, pool[pick]])
        Y = np.vstack([Y, pool_truth[pick]])
        if len(X) >= 2 and len(X) % args.refit_every == 0 and len(X) <= args.refit_until:
            gp.fit(X, Y, seed)
        elif len(X) >= 2 and len(X) < args.refit_every:
            gp.mean = Y.mean(0)
    return curve


def configurations(lo, hi, count, seed, scramble=True):
    h = qmc.Halton(d=len(lo), scramble=scramble, seed=seed).random(count)
    return lo + h * (hi - lo)


def summarize(results, budget):
    """Prints the medians, the per-seed ratio and the measurements the oracle needs."""
    finals = {s: np.array([r[s][-1][1] for r in results]) for s in ("random", "oracle")}
    ratios = finals["oracle"] / finals["random"]
    print(f"median final: random {1e3 * np.median(finals['random']):.2f} mm (worst "
          f"{1e3 * finals['random'].max():.2f}), oracle {1e3 * np.median(finals['oracle']):.2f} mm "
          f"(worst {1e3 * finals['oracle'].max():.2f}); oracle/random per seed: median "
          f"{np.median(ratios):.3f}, range {ratios.min():.3f} to {ratios.max():.3f}")
    # Measurements to reach random's median final error: oracle against the budget.
    target = np.median(finals["random"])
    reach = [next((n for n, e in r["oracle"] if e <= target), None) for r in results]
    print("oracle measurements to reach random's median final error:",
          [x if x is not None else f">{budget}" for x in reach])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("scenario")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=1,
                   help="seeds first-seed .. first-seed + seeds - 1 (split a run over processes)")
    p.add_argument("--budget", type=int, default=300)
    p.add_argument("--candidates", type=int, default=64)
    p.add_argument("--pool", type=int, default=4000)
    p.add_argument("--reference", type=int, default=500)
    p.add_argument("--holdout", type=int, default=500)
    p.add_argument("--range-fraction", type=float, default=0.8)
    p.add_argument("--refit-every", type=int, default=10)
    p.add_argument("--refit-until", type=int, default=200)
    p.add_argument("--every", type=int, default=10, help="score the hold-out set every N")
    p.add_argument("--json", help="write the curves here")
    p.add_argument("--merge", nargs="+", metavar="JSON",
                   help="print the summary of earlier --json outputs (seed ranges run apart)")
    args = p.parse_args()
    if args.merge:
        runs = [json.load(open(f)) for f in args.merge]
        summarize(sorted((r for d in runs for r in d["runs"]), key=lambda r: r["seed"]),
                  runs[0]["args"]["budget"])
        return 0

    results = []
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        arm = twincal.SimulatedArm(args.scenario, seed)
        robot = arm.robot
        lo, hi = np.array(robot.lower_limits), np.array(robot.upper_limits)
        mid, half = (lo + hi) / 2, (hi - lo) / 2 * args.range_fraction
        pool = configurations(mid - half, mid + half, args.pool, 1000 + seed)
        safe = lambda Q: Q[[arm.is_safe(q)[0] for q in Q]]
        pool = safe(pool)
        ref = safe(configurations(mid - half, mid + half, args.reference, 2000 + seed))
        hold = safe(configurations(mid - half, mid + half, args.holdout, 3000 + seed))
        truth = [position_residual(arm, robot, Q) for Q in (pool, ref, hold)]
        row = {"seed": seed}
        for strategy in ("random", "oracle"):
            row[strategy] = run(arm, robot, pool, truth[0], ref, truth[1], hold, truth[2],
                                strategy, args, seed)
        ratio = row["oracle"][-1][1] / row["random"][-1][1]
        print(f"seed {seed}: random {1e3 * row['random'][-1][1]:.2f} mm, oracle "
              f"{1e3 * row['oracle'][-1][1]:.2f} mm, ratio {ratio:.3f}", flush=True)
        results.append(row)

    summarize(results, args.budget)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "runs": results}, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
