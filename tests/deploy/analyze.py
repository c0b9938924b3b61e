#!/usr/bin/env python3
"""Assertions of scripts/test-deploy.sh over what tests/deploy/ground_probe recorded.

CSV rows: topic,reception_ns,source_ns,bytes (both clocks are the one host clock: every container
shares the kernel). Windows are [start_ns, end_ns] of reception time. Each command prints one line
saying what it measured and exits 1 when the property does not hold.
"""
import argparse
import json
import os
import subprocess
import sys


def load(path):
    rows = []
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                t, rx, src, n = line.strip().split(",")
                rows.append((t, int(rx), int(src), int(n)))
    return rows


def in_window(rows, topic, window, key=1):
    lo, hi = window if window else (-1, 1 << 63)
    return [r for r in rows if r[0] == topic and lo <= r[key] <= hi]


def fail(msg):
    print(msg)
    sys.exit(1)


def cmd_counts(a):
    rows = load(a.csv)
    got = {}
    bad = []
    for spec in a.expect:
        topic, n = spec.split("=")
        got[topic] = len(in_window(rows, topic, a.window))
        if (got[topic] != int(n)) if a.exact else (got[topic] < int(n)):
            bad.append(f"{topic} {got[topic]} {'!=' if a.exact else '<'} {n}")
    line = "received " + ", ".join(f"{t} {n}" for t, n in got.items())
    if bad:
        fail(line + " -- " + "; ".join(bad))
    print(line)


def rate(rows, topic, window):
    r = in_window(rows, topic, window)
    return len(r) / ((window[1] - window[0]) * 1e-9)


def cmd_rate(a):
    now, before = rate(load(a.csv), a.topic, a.window), rate(load(a.csv), a.topic, a.baseline_window)
    line = f"{a.topic} {now:.1f} Hz during, {before:.1f} Hz before"
    if before <= 0 or now < a.min_ratio * before:
        fail(line + f" (ratio < {a.min_ratio})")
    print(line)


def cmd_delivered(a):
    # Samples the onboard side received in the window (by source time) that the ground also got.
    sent = {r[2] for r in in_window(load(a.onboard_csv), a.topic, a.window, key=2)}
    got = {r[2] for r in in_window(load(a.ground_csv), a.topic, a.window, key=2)}
    frac = len(sent & got) / len(sent) if sent else 0.0
    line = f"{a.topic}: {len(sent & got)} of {len(sent)} onboard samples at the ground ({100 * frac:.2f} %)"
    if frac < a.min_fraction:
        fail(line)
    print(line)


def pct(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * len(v)))]


def cmd_latency(a):
    lat = [(r[1] - r[2]) * 1e-6 for r in in_window(load(a.csv), a.topic, a.window)]
    if not lat:
        fail(f"{a.topic}: no samples in the window")
    p50, p99 = pct(lat, 0.5), pct(lat, 0.99)
    line = f"{a.topic} latency p50 {p50:.1f} ms, p99 {p99:.1f} ms, max {max(lat):.1f} ms over {len(lat)} samples"
    if p50 > a.p50_max_ms or p99 > a.p99_max_ms:
        fail(line + f" (limits {a.p50_max_ms} / {a.p99_max_ms} ms)")
    print(line)


def cmd_gap(a):
    rx = [r[1] for r in in_window(load(a.csv), a.topic, a.window)]
    if len(rx) < 2:
        fail(f"{a.topic}: {len(rx)} samples in the window")
    gap = max((b - x) * 1e-9 for x, b in zip(rx, rx[1:]))
    gap = max(gap, (rx[0] - a.window[0]) * 1e-9, (a.window[1] - rx[-1]) * 1e-9)
    line = f"{a.topic}: {len(rx)} samples, largest gap {gap:.3f} s"
    if gap > a.max_gap_s:
        fail(line + f" (> {a.max_gap_s} s)")
    print(line)


def cmd_recovery(a):
    # Per kill: the first sample *published* after it (source time) reaching the ground; a sample
    # already in flight does not count. Several kills: p50 and max over them.
    rows = [r for r in load(a.csv) if r[0] == a.topic]
    dts = []
    for k in a.after:
        after = [r[1] for r in rows if r[2] > k]
        if not after:
            fail(f"{a.topic}: nothing published after the kill at {k} reached the ground")
        dts.append((min(after) - k) * 1e-9)
    if len(dts) == 1:
        line = f"{a.topic}: first new sample at the ground {dts[0]:.3f} s after the kill"
    else:
        line = (f"{a.topic}: first new sample at the ground after {len(dts)} kills: p50 {pct(dts, 0.5):.3f} s, "
                f"max {max(dts):.3f} s (min {min(dts):.3f} s)")
    if max(dts) > a.max_s:
        fail(line + f" (> {a.max_s} s)")
    print(line)


def cmd_capped(a):
    # The writer's flow controller bounds the bytes/s of `topic` on the link; depth publishes one
    # `reference` sample per preview, so previews/references is the fraction the link carried.
    rows = load(a.csv)
    lo, hi = a.window
    got = in_window(rows, a.topic, a.window)
    ref = in_window(rows, a.reference, a.window)
    bps = sum(r[3] for r in got) / ((hi - lo) * 1e-9)
    line = (f"{a.topic}: {bps / 1e3:.1f} kB/s, {len(got)} samples vs {len(ref)} {a.reference} "
            f"(cap {a.max_bytes_per_s / 1e3:.0f} kB/s, at least {100 * a.min_fraction:.0f} % expected)")
    if not got or bps > a.max_bytes_per_s or len(got) < a.min_fraction * len(ref):
        fail(line)
    print(line)


def cmd_denied(a):
    with open(a.json) as f:
        # Fast DDS logs to stdout too: only the probe's JSON lines count.
        topics = {d["topic"]: d for d in map(json.loads, (l for l in f if l.startswith("{")))}
    if not topics:
        fail(f"{a.json}: the probe reported nothing (see its .err file)")
    if a.topic not in topics or not topics[a.topic]["denied"]:
        fail(f"{a.topic}: reader was created ({topics.get(a.topic)})")
    print(f"{a.topic}: reader refused by access control")


def cmd_mcap(a):
    out = subprocess.run([a.flexstereo, "mcap", "info", a.file], capture_output=True, text=True)
    if out.returncode != 0:
        fail(f"mcap info failed: {out.stderr.strip()}")
    missing = []
    for t in a.topics:
        lines = [l for l in out.stdout.splitlines() if t in l.split()]
        if not lines or not any(tok.isdigit() and int(tok) > 0 for tok in lines[0].split()):
            missing.append(t)
    if missing:
        fail("no messages for " + ", ".join(missing) + " in:\n" + out.stdout)
    print(f"{a.file}: messages on " + ", ".join(a.topics))


# What plaintext RTPS of this system shows: a topic name no permissions document lists (SEDP; the
# handshake legitimately carries the signed permissions, topic patterns included), type names (SEDP)
# and JPEG headers (preview payloads).
MARKERS = [b"rt/flexstereo/stereo/pair", b"flexstereo_msgs::msg::dds_", b"JFIF"]


def cmd_plaintext(a):
    with open(a.pcap, "rb") as f:
        data = f.read()
    found = [m.decode() for m in MARKERS if m in data]
    line = f"{len(data)} bytes captured; plaintext markers found: {found or 'none'}"
    if len(data) < 10000:
        fail(line + " (capture too small to judge)")
    if (a.expect == "absent" and found) or (a.expect == "present" and len(found) < len(MARKERS)):
        fail(line)
    print(line)


def main():
    p = argparse.ArgumentParser(description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    win = dict(nargs=2, type=int, metavar=("START_NS", "END_NS"))
    c = sub.add_parser("counts"); c.add_argument("csv"); c.add_argument("expect", nargs="+")
    c.add_argument("--window", **win); c.add_argument("--exact", action="store_true")
    c = sub.add_parser("rate"); c.add_argument("csv"); c.add_argument("topic")
    c.add_argument("--window", required=True, **win); c.add_argument("--baseline-window", required=True, **win)
    c.add_argument("--min-ratio", type=float, required=True)
    c = sub.add_parser("delivered"); c.add_argument("onboard_csv"); c.add_argument("ground_csv"); c.add_argument("topic")
    c.add_argument("--window", required=True, **win); c.add_argument("--min-fraction", type=float, required=True)
    c = sub.add_parser("latency"); c.add_argument("csv"); c.add_argument("topic"); c.add_argument("--window", **win)
    c.add_argument("--p50-max-ms", type=float, required=True); c.add_argument("--p99-max-ms", type=float, required=True)
    c = sub.add_parser("gap"); c.add_argument("csv"); c.add_argument("topic")
    c.add_argument("--window", required=True, **win); c.add_argument("--max-gap-s", type=float, required=True)
    c = sub.add_parser("recovery"); c.add_argument("csv"); c.add_argument("topic")
    c.add_argument("--after", type=int, nargs="+", required=True); c.add_argument("--max-s", type=float, required=True)
    c = sub.add_parser("capped"); c.add_argument("csv"); c.add_argument("topic"); c.add_argument("reference")
    c.add_argument("--window", required=True, **win); c.add_argument("--max-bytes-per-s", type=float, required=True)
    c.add_argument("--min-fraction", type=float, required=True)
    c = sub.add_parser("denied"); c.add_argument("json"); c.add_argument("topic")
    c = sub.add_parser("mcap"); c.add_argument("flexstereo"); c.add_argument("file"); c.add_argument("topics", nargs="+")
    c = sub.add_parser("plaintext"); c.add_argument("pcap"); c.add_argument("--expect", choices=["present", "absent"], required=True)
    a = p.parse_args()
    globals()["cmd_" + a.cmd](a)


if __name__ == "__main__":
    main()
