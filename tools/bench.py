#!/usr/bin/env python3
"""Benchmarks of `lmm render` (not timed tests): runs a matrix of renders with
repetitions and writes a Markdown table of medians and spreads.

  tools/bench.py rt   [--reps 5] [--out docs/bench-rt.md]
      method rt on gazebo, park, garden at 1024^2, 2 threads: load, BVH build,
      render and Mrays/s.
  tools/bench.py lmm  [--reps 3] [--sizes 1024,2048] [--out docs/bench-lmm.md]
      the paper's matrix (paper.md section 5) for base LMM with the embree
      module: scene x size x h x r/h, time per stage, with the paper's seconds.

Standard library only. Every figure comes from --stats-json of the runs made
here; the machine is named in the output. Medians of --reps runs, spread as
min..max: the machine may be shared and noisy.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LMM = os.path.join(ROOT, "build", "release", "bin", "lmm")
PAPER_LMM = {  # paper.md section 5, base LMM seconds: (scene, size, h, r/h) -> s
    ("gazebo", 1024, 2.0, 2.1): 13.2, ("gazebo", 1024, 2.0, 3.1): 20.5,
    ("gazebo", 1024, 1.0, 2.1): 18.4, ("gazebo", 1024, 1.0, 3.1): 28.9,
    ("gazebo", 2048, 2.0, 2.1): 45.4, ("gazebo", 2048, 2.0, 3.1): 69.9,
    ("gazebo", 2048, 1.0, 2.1): 51.1, ("gazebo", 2048, 1.0, 3.1): 79.1,
    ("park", 1024, 2.0, 2.1): 27.0, ("park", 1024, 2.0, 3.1): 34.0,
    ("park", 1024, 1.0, 2.1): 37.0, ("park", 1024, 1.0, 3.1): 50.8,
    ("park", 2048, 2.0, 2.1): 90.6, ("park", 2048, 2.0, 3.1): 109.6,
    ("park", 2048, 1.0, 2.1): 101.8, ("park", 2048, 1.0, 3.1): 127.5,
    ("garden", 1024, 2.0, 2.1): 24.1, ("garden", 1024, 2.0, 3.1): 31.4,
    ("garden", 1024, 1.0, 2.1): 37.2, ("garden", 1024, 1.0, 3.1): 55.3,
    ("garden", 2048, 2.0, 2.1): 65.4, ("garden", 2048, 2.0, 3.1): 89.0,
    ("garden", 2048, 1.0, 2.1): 81.4, ("garden", 2048, 1.0, 3.1): 115.0,
}


def machine():
    model = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = ""
    try:
        with open("/proc/meminfo") as f:
            kb = int(f.readline().split()[1])
            mem = f", {kb / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    return f"{model}, {os.cpu_count()} logical CPUs{mem}, {platform.platform()}"


def render(scene, args):
    with tempfile.TemporaryDirectory() as tmp:
        stats = os.path.join(tmp, "stats.json")
        cmd = [LMM, "render", os.path.join(ROOT, "scenes", scene + ".json"), "-o",
               os.path.join(tmp, "out.pfm"), "--quiet", "--stats-json", stats] + args
        subprocess.run(cmd, check=True)
        with open(stats) as f:
            return json.load(f)


def med(xs):
    return statistics.median(xs)


def spread(xs, fmt="{:.3f}"):
    return f"{fmt.format(med(xs))} ({fmt.format(min(xs))}..{fmt.format(max(xs))})"


def bench_rt(a):
    rows = []
    for scene in ["gazebo", "park", "garden"]:
        runs = [render(scene, ["--method", "rt", "--threads", "2", "--size", "1024x1024"])
                for _ in range(a.reps)]
        rays = lambda r: sum(r["rays"].values())
        rows.append((scene, runs[0]["triangles"],
                     spread([r["stages"]["load"] for r in runs]),
                     spread([r["stages"]["bvh.build"] for r in runs]),
                     spread([r["render_s"] for r in runs]),
                     spread([rays(r) / r["render_s"] * 1e-6 for r in runs], "{:.1f}"),
                     f"{rays(runs[0]) / 1e6:.2f}"))
    out = [f"Machine: {machine()}  ",
           f"`lmm render --method rt --threads 2 --size 1024x1024`, {a.reps} runs each; "
           "median (min..max), seconds.", "",
           "| scene | triangles | load | bvh.build | render | Mrays/s | Mrays |",
           "|---|---|---|---|---|---|---|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"


def bench_lmm(a):
    sizes = [int(s) for s in a.sizes.split(",")]
    out = [f"Machine: {machine()}  ",
           f"`lmm render --method lmm --visibility embree --threads 2`, {a.reps} runs each; "
           "median (min..max) seconds. `render` = camera.depth + lightmesh.fill + shade.", "",
           "`shade / Embree`: the shade stage against Embree alone replaying the same queries "
           "(`--replay-shade`).", "",
           "| scene | size | h | r/h | render | camera.depth | lightmesh.fill | shade | shade / Embree | "
           "segment tests | nodes (per light) | B/node | paper LMM | paper / ours |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for scene in ["gazebo", "park", "garden"]:
        for size in sizes:
            for h in [2.0, 1.0]:
                for q in [2.1, 3.1]:
                    runs = [render(scene, ["--method", "lmm", "--threads", "2", "--size",
                                           f"{size}x{size}", "--h", str(h), "--r-over-h", str(q),
                                           "--replay-shade"])
                            for _ in range(a.reps)]
                    lm = runs[0]["lightmesh"]
                    st = lambda k: [r["stages"][k] for r in runs]
                    paper = PAPER_LMM[(scene, size, h, q)]
                    ours = med([r["render_s"] for r in runs])
                    out.append(f"| {scene} | {size}² | {h:g} | {q:g} | {spread([r['render_s'] for r in runs])} | "
                               f"{med(st('camera.depth')):.3f} | {med(st('lightmesh.fill')):.3f} | "
                               f"{med(st('shade')):.3f} | "
                               f"{med([r['shade_replay']['ratio'] for r in runs]):.2f} | "
                               f"{lm['segment_tests'] / 1e6:.2f} M | "
                               f"{'/'.join(str(n) for n in lm['nodes_touched'])} | "
                               f"{lm['bytes_per_touched_node']:.1f} | {paper:g} | {paper / ours:.0f}× |")
                    print(out[-1], file=sys.stderr)
    return "\n".join(out) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("what", choices=["rt", "lmm"])
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--sizes", default="1024,2048")
    p.add_argument("--out", help="write the Markdown table here (default: stdout)")
    a = p.parse_args()
    if not os.path.exists(LMM):
        sys.exit(f"bench: {LMM} not found; build first (tools/setup.sh test)")
    text = bench_rt(a) if a.what == "rt" else bench_lmm(a)
    if a.out:
        with open(a.out + ".tmp", "w") as f:
            f.write(text)
        os.replace(a.out + ".tmp", a.out)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
