#!/usr/bin/python3
"""Plots of a `flexstereo eval` output folder (called by the runner; also usable by hand):
    /usr/bin/python3 tools/plot_eval.py OUT_DIR
Reads metrics.json, errors/<config>.csv, depth_errors.csv and depth/<name>/<t_ns>.tiff; writes
OUT_DIR/plots/{pose_errors,consistency_<config>,nrmse_box,depth_box,coverage,noise_sweep,triptych_<t_ns>}.png
(consistency_<config>: only with errors/<config>_sigma.csv, the covariances of a recording)."""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import colors  # noqa: E402
from PIL import Image  # noqa: E402

ORDER = ["fixed", "visual_prior", "imu_prior", "full", "imu_only"]
LABEL = {"fixed": "Fixed", "visual_prior": "Visual + Prior", "imu_prior": "IMU + Prior", "full": "Full",
         "imu_only": "IMU only (no prior)"}


def load_errors(out):
    errs = {}
    for c in ORDER:
        p = os.path.join(out, "errors", c + ".csv")
        if os.path.exists(p):
            a = np.loadtxt(p, delimiter=",", comments="#", ndmin=2)
            if a.size:
                errs[c] = a
    return errs


def plot_pose_errors(out, errs):
    fig, axes = plt.subplots(6, 1, figsize=(10, 12), sharex=True)
    names = ["δθx [deg]", "δθy [deg]", "δθz [deg]", "Δpx [mm]", "Δpy [mm]", "Δpz [mm]"]
    t0 = min(a[0, 0] for a in errs.values())
    for c, a in errs.items():
        if c == "imu_only":  # diverges: its own plot (imu_only_divergence.png)
            continue
        step = max(1, len(a) // 4000)  # enough points for the eye, small files
        t = (a[::step, 0] - t0) * 1e-9
        for k in range(6):
            axes[k].plot(t, a[::step, 1 + k], lw=0.7, label=LABEL.get(c, c))
    for k in range(6):
        axes[k].set_ylabel(names[k])
        axes[k].grid(alpha=0.3)
    axes[0].legend(loc="upper right", ncol=4, fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Relative pose error δ = pose_error(T_true, T_est) per axis")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "plots", "pose_errors.png"), dpi=110)
    plt.close(fig)


def plot_consistency(out, errs):
    """Each configuration with published covariances (a recording scored with --mcap): its error per axis
    inside the ±3σ it claimed, and the share of estimates inside."""
    names = ["δθx [deg]", "δθy [deg]", "δθz [deg]", "Δpx [mm]", "Δpy [mm]", "Δpz [mm]"]
    for c, a in errs.items():
        p = os.path.join(out, "errors", c + "_sigma.csv")
        if not os.path.exists(p):
            continue
        s = np.loadtxt(p, delimiter=",", comments="#", ndmin=2)
        if not s.size:
            continue
        fig, axes = plt.subplots(6, 1, figsize=(10, 12), sharex=True)
        t0 = a[0, 0]
        step = max(1, len(a) // 4000)
        t = (a[::step, 0] - t0) * 1e-9
        for k in range(6):
            sig = np.interp(a[::step, 0], s[:, 0], s[:, 1 + k])
            e = a[::step, 1 + k]
            inside = np.mean(np.abs(a[:, 1 + k]) <= 3 * np.interp(a[:, 0], s[:, 0], s[:, 1 + k])) * 100
            axes[k].fill_between(t, -3 * sig, 3 * sig, color="C0", alpha=0.2, lw=0, label="±3σ published")
            axes[k].plot(t, e, lw=0.7, color="C3", label="error")
            axes[k].set_ylabel(names[k])
            axes[k].set_title("%.1f %% inside ±3σ" % inside, fontsize=8, loc="right")
            axes[k].grid(alpha=0.3)
        axes[0].legend(loc="upper left", fontsize=8)
        axes[-1].set_xlabel("time [s]")
        fig.suptitle("%s: error and its published ±3σ per axis (Gaussian: 99.7 %% inside)" % LABEL.get(c, c))
        fig.tight_layout()
        fig.savefig(os.path.join(out, "plots", "consistency_%s.png" % c), dpi=110)
        plt.close(fig)


def plot_nrmse_box(out, errs, metrics):
    cs = [c for c in ORDER if c in errs]
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.boxplot([errs[c][:, 7] for c in cs], vert=False, showmeans=True, meanline=True, showfliers=False,
               labels=[LABEL[c] for c in cs])
    paper = {"full": 0.124, "imu_prior": 0.128, "visual_prior": 0.578, "fixed": 0.667}
    for i, c in enumerate(cs):
        if c in paper:
            ax.plot(paper[c], i + 1, "r|", ms=18, mew=2, label="paper median" if i == 0 else None)
    ax.set_xscale("log")
    ax.set_xlabel("normalised error ‖δ/σ‖/√6 per estimate (dashed: mean)")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "plots", "nrmse_box.png"), dpi=110)
    plt.close(fig)


def plot_depth_box(out):
    p = os.path.join(out, "depth_errors.csv")
    if not os.path.exists(p):
        return
    dz, inc = {}, {}
    with open(p) as f:
        for row in csv.reader(line for line in f if not line.startswith("#")):
            c = row[1].strip()
            if c == "true":
                continue
            dz.setdefault(c, []).append(float(row[2]))
            inc.setdefault(c, []).append(float(row[3]))
    cs = [c for c in ORDER if c in dz]
    if not cs:
        return
    fig, axes = plt.subplots(2, 1, figsize=(8, 5))
    for ax, data, title in ((axes[0], dz, "Accuracy Δz(D, D̂) [m]"), (axes[1], inc, "Completeness Δ#(D, D̂)")):
        vals = [np.array([v for v in data[c] if np.isfinite(v)]) for c in cs]
        ax.boxplot(vals, vert=False, showmeans=True, meanline=True, showfliers=False, labels=[LABEL[c] for c in cs])
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "plots", "depth_box.png"), dpi=110)
    plt.close(fig)


def plot_coverage(out, metrics):
    """Share of the pixels that can have depth that got one, per band of rendered depth."""
    edges = metrics.get("coverage_bands_m")
    rows = [("true pose", metrics.get("true_pose_depth"))]
    rows += [(LABEL[c], metrics["configs"][c].get("depth")) for c in ORDER if c in metrics.get("configs", {})]
    rows = [(n, d) for n, d in rows if d and d.get("coverage_band_mean") and d.get("coverage_mean") is not None]
    if not edges or len(edges) != 2 or not rows:
        return
    bands = [f"< {edges[0]:.0f} m", f"{edges[0]:.0f}–{edges[1]:.0f} m", f"> {edges[1]:.0f} m", "all"]
    fig, ax = plt.subplots(figsize=(8, 3.8))
    width = 0.8 / len(rows)
    x = np.arange(len(bands))
    for k, (name, d) in enumerate(rows):
        vals = [v if v is not None else np.nan for v in d["coverage_band_mean"]] + [d["coverage_mean"]]
        ax.bar(x + (k - (len(rows) - 1) / 2) * width, 100 * np.array(vals, dtype=float), width, label=name)
    ax.set_xticks(x)
    ax.set_xticklabels(bands)
    ax.set_ylabel("covered [% of the pixels that can have depth]")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=8, ncol=3)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "plots", "coverage.png"), dpi=110)
    plt.close(fig)


def read_tiff(path):
    return np.array(Image.open(path), dtype=np.float32) if os.path.exists(path) else None


def plot_triptychs(out, metrics):
    lo, hi = metrics.get("preview_depth_range_m", [10.0, 400.0])
    norm = colors.LogNorm(vmin=lo, vmax=hi)
    cmap = plt.get_cmap("jet_r").copy()
    cmap.set_bad("black")
    wanted = {"triptych_%d.png" % t for t in metrics.get("triptych_t_ns", [])}
    for old in os.listdir(os.path.join(out, "plots")):  # stale frames of an earlier run in the same OUT
        if old.startswith("triptych_") and old not in wanted:
            os.remove(os.path.join(out, "plots", old))
    for t in metrics.get("triptych_t_ns", []):
        panels = [("true", "D(T)  true pose"), ("full", "D(T̂)  estimate (full)"), ("fixed", "D(T_μ)  fixed baseline")]
        maps = [(read_tiff(os.path.join(out, "depth", n, "%d.tiff" % t)), title) for n, title in panels]
        maps = [(m, title) for m, title in maps if m is not None]
        if not maps:
            continue
        fig, axes = plt.subplots(1, len(maps), figsize=(5 * len(maps), 3.6))
        axes = np.atleast_1d(axes)
        for ax, (m, title) in zip(axes, maps):
            valid = np.isfinite(m)
            im = ax.imshow(np.ma.masked_invalid(m), cmap=cmap, norm=norm)
            ax.set_title("%s, %.0f %% valid" % (title, 100.0 * valid.mean()), fontsize=9)
            ax.axis("off")
        fig.colorbar(im, ax=list(axes), fraction=0.02, pad=0.01, label="depth [m] (black: invalid)")
        fig.suptitle("t = %.2f s" % (t * 1e-9), fontsize=10)
        fig.savefig(os.path.join(out, "plots", "triptych_%d.png" % t), dpi=100, bbox_inches="tight")
        plt.close(fig)


def plot_imu_only(out, errs):
    """The paper's claim that the EKF with IMUs and no prior diverges: |error| over time, log scale."""
    if "imu_only" not in errs:
        return
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    t0 = min(a[0, 0] for a in errs.values())
    for c in ("imu_only", "imu_prior", "full"):
        if c not in errs:
            continue
        a = errs[c]
        step = max(1, len(a) // 4000)
        t = (a[::step, 0] - t0) * 1e-9
        axes[0].semilogy(t, np.abs(a[::step, 1]) + 1e-6, lw=0.7, label=LABEL[c])
        axes[1].semilogy(t, np.abs(a[::step, 6]) + 1e-3, lw=0.7, label=LABEL[c])
    axes[0].set_ylabel("|δθx| [deg]")
    axes[1].set_ylabel("|Δpz| [mm]")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    fig.suptitle("Without the prior the IMUs alone drift away")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "plots", "imu_only_divergence.png"), dpi=110)
    plt.close(fig)


def plot_noise_sweep(out, metrics):
    """NRMSE median, roll and z RMSE against the noise variance multiple; with several flights per
    multiple (`eval --sweep`) the bars span their min-max."""
    sweep = metrics.get("noise_sweep")
    if not sweep:
        return
    panels = (("nrmse_median", "NRMSE median", lambda c: c.get("nrmse_median")),
              ("roll_rmse_deg", "roll RMSE [deg]", lambda c: (c.get("rmse_rot_deg") or [None])[0]),
              ("z_rmse_mm", "z RMSE [mm]", lambda c: (c.get("rmse_pos_mm") or [None] * 3)[2]))
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    for ax, (key, name, get) in zip(axes, panels):
        for c in ORDER:
            pts = [(p["multiplier"], get(p["configs"][c]), p["configs"][c].get("spread", {}).get(key, {}))
                   for p in sweep if c in p["configs"] and get(p["configs"][c]) is not None]
            if not pts:
                continue
            x = np.array([q[0] for q in pts])
            y = np.array([q[1] for q in pts])
            lo = np.array([q[2].get("min") if q[2].get("min") is not None else q[1] for q in pts])
            hi = np.array([q[2].get("max") if q[2].get("max") is not None else q[1] for q in pts])
            ax.errorbar(x, y, yerr=[y - lo, hi - y], fmt="o-", capsize=3, label=LABEL[c])
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("IMU noise variance multiple (ADIS16448 = 1)")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "plots", "noise_sweep.png"), dpi=110)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    with open(os.path.join(out, "metrics.json")) as f:
        metrics = json.load(f)
    os.makedirs(os.path.join(out, "plots"), exist_ok=True)
    errs = load_errors(out)
    if errs:
        plot_pose_errors(out, errs)
        plot_consistency(out, errs)
        plot_nrmse_box(out, errs, metrics)
        plot_imu_only(out, errs)
    plot_depth_box(out)
    plot_coverage(out, metrics)
    plot_triptychs(out, metrics)
    plot_noise_sweep(out, metrics)
    print("plots written to " + os.path.join(out, "plots"), file=sys.stderr)


if __name__ == "__main__":
    main()
