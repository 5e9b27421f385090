"""Training report: validation loss vs CPU time of several runs (plot + markdown table).

    python -m export training-report --runs runs/curve_small runs/curve_medium \
        --out reports/training --name depth_width

Reads each run's log.txt (start/done events) and curve.jsonl (val losses over CPU seconds).
"""

from __future__ import annotations

import argparse
import json
import os


def read_run(run_dir: str) -> dict:
    log_path, curve_path = os.path.join(run_dir, "log.txt"), os.path.join(run_dir, "curve.jsonl")
    for p in (log_path, curve_path):
        if not os.path.isfile(p):
            raise FileNotFoundError(f"training_report: {p} is missing (is {run_dir!r} a training run?)")
    events = [json.loads(x) for x in open(log_path) if x.strip()]
    start = next((e for e in events if e.get("event") == "start"), None)
    if start is None:
        raise ValueError(f"training_report: {log_path} has no start event")
    done = [e for e in events if e.get("event") == "done"]
    curve = [json.loads(x) for x in open(curve_path) if x.strip()]
    # wall-clock: per session (split at resume events) the largest wall time logged, summed
    sessions, cur = [], 0.0
    for e in events:
        if e.get("event") == "resume":
            sessions.append(cur)
            cur = 0.0
        cur = max(cur, float(e.get("wall_s", e.get("wall_s_this_session", 0.0))))
    sessions.append(cur)
    return {"name": os.path.basename(os.path.normpath(run_dir)), "start": start,
            "done": done[-1] if done else None, "wall_s": sum(sessions), "curve": curve}


def describe(cfg: dict) -> str:
    s = f"{cfg['kind']} d={cfg['d_model']} {cfg['enc_layers']}+{cfg['dec_layers']}L ff={cfg['ff']}"
    if cfg["kind"] == "macvae":
        s += f" canon={cfg['canon']} prevnet={cfg['prevnet_frames']} shared={cfg['shared_latent']}"
    return s + f" style={cfg['use_style']}"


def table(runs: list[dict]) -> str:
    rows = ["| run | model | params | batch | lr | steps | CPU s | wall s | val total | val vertex (m) | val pose | val KL |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        s, last = r["start"], r["curve"][-1]
        best = min(c["val_total"] for c in r["curve"])
        rows.append(f"| {r['name']} | {describe(s['config'])} | {s['params']:,} | {s['batch_size']} | {s['lr']:g} | "
                    f"{last['step']} | {last['elapsed_s']:.0f} | {r['wall_s']:.0f} | {last['val_total']:.4f} "
                    f"(best {best:.4f}) | {last['val_vertex']:.4f} | {last['val_pose']:.4f} | {last['val_kl']:.1f} |")
    return "\n".join(rows)


def plot(runs: list[dict], path: str, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for r in runs:
        xs = [c["elapsed_s"] for c in r["curve"]]
        ax[0].plot(xs, [c["val_total"] for c in r["curve"]], marker=".", label=r["name"])
        ax[1].plot(xs, [c["val_vertex"] for c in r["curve"]], marker=".", label=r["name"])
    ax[0].set_ylabel("val total loss")
    ax[1].set_ylabel("val vertex L1 (m)")
    for a in ax:
        a.set_yscale("log")  # the first point is 10-30x the rest; the later progress is what tells runs apart
        a.set_xlabel("training CPU seconds (1 thread)")
        a.grid(alpha=0.3)
        a.legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export training-report", description=__doc__.split("\n")[0])
    ap.add_argument("--runs", nargs="+", required=True)
    ap.add_argument("--out", default="reports/training")
    ap.add_argument("--name", required=True, help="file stem: <out>/<name>.md and .png")
    ap.add_argument("--title", default="validation loss vs CPU time")
    ap.add_argument("--note", default="", help="text placed under the table")
    args = ap.parse_args(argv)
    runs = [read_run(r) for r in args.runs]
    os.makedirs(args.out, exist_ok=True)
    png = os.path.join(args.out, f"{args.name}.png")
    plot(runs, png, args.title)
    md = os.path.join(args.out, f"{args.name}.md")
    with open(md, "w") as f:
        f.write(f"# {args.title}\n\n![curve]({args.name}.png)\n\n{table(runs)}\n\n")
        f.write("CPU s = process CPU time of the single-threaded training loop (validation excluded), the budget "
                "unit; wall s = wall-clock on the shared 2-core machine. Val = the val split's windows "
                "reconstructed with the posterior mean.\n")
        if args.note:
            f.write(f"\n{args.note}\n")
    print(f"wrote {md} and {png}")
    print(table(runs))
