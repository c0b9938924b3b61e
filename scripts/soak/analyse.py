#!/usr/bin/python3
"""Soak analysis (scripts/soak.sh): OUT/samples.csv + OUT/latency.csv -> OUT/soak.csv (one row per sample
time: every process's RSS and fds, windowed p50 latencies), OUT/soak.png, OUT/summary.md. Exit 1 when a
threshold (documented in scripts/soak.sh) is exceeded."""
import csv
import statistics
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RSS_GROWTH_FRAC, RSS_GROWTH_MIN_KIB, FD_GROWTH = 0.10, 16 * 1024, 2
LAT_DRIFT_FRAC, LAT_DRIFT_MIN_MS = 0.50, 10.0

out = sys.argv[1]
samples = defaultdict(list)  # process -> [(t, rss, fds, threads, cpu)]
for r in csv.DictReader(open(f"{out}/samples.csv")):
    samples[r["process"]].append((int(r["t_s"]), int(r["rss_kib"]), int(r["fds"]), int(r["threads"]), float(r["cpu_s"])))
times = sorted({t for rows in samples.values() for t, *_ in rows})
if len(times) < 5:
    sys.exit("soak: fewer than 5 samples, nothing to judge")
t_end = times[-1]

lat = defaultdict(list)  # kind -> [(t_s since start, ms)]
t0_ns = None
for r in csv.DictReader(open(f"{out}/latency.csv")):
    pub = int(r["output_pub_ns"])
    t0_ns = pub if t0_ns is None else min(t0_ns, pub)
    lat[r["kind"]].append((pub, float(r["latency_ms"])))
# Latency rows are on the wall clock, samples on seconds since start: align both ends of the run.
for kind in lat:
    lat[kind] = [((pub - t0_ns) * 1e-9, ms) for pub, ms in lat[kind]]


def window(rows, a, b):  # rows whose time lies in [a, b) fractions of the run
    return [r for r in rows if a * t_end <= r[0] < b * t_end or (b >= 1.0 and r[0] >= a * t_end)]


def pct(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, int(p / 100 * (len(v) - 1) + 0.5))] if v else float("nan")


failures, lines = [], []
lines.append(f"# Soak run: {t_end / 60:.1f} min, {len(times)} samples\n")
lines.append("| process | RSS start → end [MiB] | growth after warm-up | fds start → end | threads | CPU [s] |")
lines.append("|---|---|---|---|---|---|")
for proc, rows in sorted(samples.items()):
    warm = [r for r in window(rows, 0.1, 0.2)] or rows[:2]
    last = window(rows, 0.8, 1.0) or rows[-2:]
    rss_w, rss_l = statistics.median(r[1] for r in warm), statistics.median(r[1] for r in last)
    fd_w, fd_l = max(r[2] for r in warm), max(r[2] for r in last)
    growth = rss_l - rss_w
    lines.append(f"| {proc} | {rows[0][1] / 1024:.1f} → {rows[-1][1] / 1024:.1f} | {growth / 1024:+.1f} MiB "
                 f"({100 * growth / rss_w:+.1f} %) | {rows[0][2]} → {rows[-1][2]} | {rows[-1][3]} | {rows[-1][4]:.0f} |")
    if growth > RSS_GROWTH_FRAC * rss_w and growth > RSS_GROWTH_MIN_KIB:
        failures.append(f"{proc}: RSS grew {growth / 1024:.1f} MiB after warm-up")
    if fd_l > fd_w + FD_GROWTH:
        failures.append(f"{proc}: open fds grew from {fd_w} to {fd_l}")

lines.append("\n| latency | count | p50 10–30 % [ms] | p50 last 20 % [ms] | p99 whole run [ms] |")
lines.append("|---|---|---|---|---|")
for kind, rows in sorted(lat.items()):
    early = [ms for _, ms in window(rows, 0.1, 0.3)]
    late = [ms for _, ms in window(rows, 0.8, 1.0)]
    e50, l50 = pct(early, 50), pct(late, 50)
    lines.append(f"| {kind} | {len(rows)} | {e50:.2f} | {l50:.2f} | {pct([ms for _, ms in rows], 99):.2f} |")
    if l50 > e50 * (1 + LAT_DRIFT_FRAC) and l50 - e50 > LAT_DRIFT_MIN_MS:
        failures.append(f"{kind} latency drifted: p50 {e50:.1f} -> {l50:.1f} ms")
lines.append("\n" + ("**FAIL**: " + "; ".join(failures) if failures else "**PASS**: RSS, fds and latency flat"))

# soak.csv: one row per sample time.
procs = sorted(samples)
with open(f"{out}/soak.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["t_s"] + [f"{p}_rss_kib" for p in procs] + [f"{p}_fds" for p in procs] +
               [f"{k}_p50_ms" for k in sorted(lat)])
    by_t = {p: {r[0]: r for r in rows} for p, rows in samples.items()}
    for i, t in enumerate(times):
        prev = times[i - 1] if i else 0
        row = [t] + [by_t[p].get(t, (0, "", ""))[1] for p in procs] + [by_t[p].get(t, (0, "", ""))[2] for p in procs]
        row += [f"{pct([ms for s, ms in lat[k] if prev <= s < t], 50):.3f}" for k in sorted(lat)]
        w.writerow(row)

fig, ax = plt.subplots(3, 1, figsize=(10, 10), sharex=True)
for p, rows in sorted(samples.items()):
    ax[0].plot([r[0] / 60 for r in rows], [r[1] / 1024 for r in rows], label=p)
    ax[1].plot([r[0] / 60 for r in rows], [r[2] for r in rows], label=p)
for k, rows in sorted(lat.items()):
    mids, p50s = [], []
    for i in range(1, len(times)):
        v = [ms for s, ms in rows if times[i - 1] <= s < times[i]]
        if v:
            mids.append(times[i] / 60)
            p50s.append(pct(v, 50))
    ax[2].plot(mids, p50s, label=f"{k} p50")
ax[0].set_ylabel("RSS [MiB]")
ax[1].set_ylabel("open fds")
ax[2].set_ylabel("latency [ms]")
ax[2].set_xlabel("time [min]")
for a in ax:
    a.grid(True, alpha=0.3)
    a.legend(fontsize=8)
fig.suptitle("flexstereo soak")
fig.tight_layout()
fig.savefig(f"{out}/soak.png", dpi=90)

open(f"{out}/summary.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
sys.exit(1 if failures else 0)
