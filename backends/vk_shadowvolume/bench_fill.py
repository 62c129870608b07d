#!/usr/bin/env python3
"""Times the lightmesh.fill stage with the embree and vk-shadowvolume modules
for the same nodes, side by side: for each scene and h the two runs alternate,
`--repeats` times, and the median and spread (min..max) of each are printed
as a Markdown table (and the raw runs as JSON with --json).

  backends/vk_shadowvolume/bench_fill.py --lmm build/release/bin/lmm --scenes scenes
"""
import argparse, json, os, statistics, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument("--lmm", default="build/release/bin/lmm")
ap.add_argument("--scenes", default="scenes")
ap.add_argument("--size", default="1024x1024")
ap.add_argument("--h", default="1,2")
ap.add_argument("--r-over-h", default="2.1")
ap.add_argument("--repeats", type=int, default=3)
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--json", help="write the raw runs here")
ap.add_argument("--from-json", help="print the tables of earlier raw runs; run nothing")
a = ap.parse_args()

runs = json.load(open(a.from_json)) if a.from_json else []
tmp = tempfile.mkdtemp(prefix="lmm_bench_fill_")
for scene in [] if a.from_json else ["gazebo", "park", "garden"]:
    for h in a.h.split(","):
        for rep in range(a.repeats):
            for module in ["embree", "vk-shadowvolume"]:
                st = os.path.join(tmp, "stats.json")
                cmd = [a.lmm, "render", os.path.join(a.scenes, scene + ".json"), "-o",
                       os.path.join(tmp, "out.png"), "--size", a.size, "--method", "lmm",
                       "--h", h, "--r-over-h", a.r_over_h, "--visibility", module,
                       "--threads", str(a.threads), "-q", "--stats-json", st]
                subprocess.run(cmd, check=True)
                s = json.load(open(st))
                lm = s["lightmesh"]
                m = lm.get("module_stats", {})
                runs.append({"scene": scene, "h": float(h), "module": module, "rep": rep,
                             "fill_s": s["stages"]["lightmesh.fill"], "render_s": s["render_s"],
                             "node_rays": lm["node_rays"], "module_stats": m})
                print(f"{scene} h={h} {module} rep {rep}: fill {runs[-1]['fill_s']:.3f} s, "
                      f"nodes {lm['node_rays']}", file=sys.stderr, flush=True)

if a.json and not a.from_json:
    json.dump(runs, open(a.json, "w"), indent=1)

hs = sorted({r["h"] for r in runs})

def pick(scene, h, module, key):
    return [r[key] for r in runs if r["scene"] == scene and r["h"] == h and r["module"] == module]

print("| scene | h | nodes | fill embree s (median, min-max) | fill vk-shadowvolume s | vk/embree "
      "| vk module s (median) | vk: layers, volume tris/light, gpu s, volume build s |")
print("|---|---|---|---|---|---|---|---|")
for scene in ["gazebo", "park", "garden"]:
    for h in hs:
        e, v = pick(scene, h, "embree", "fill_s"), pick(scene, h, "vk-shadowvolume", "fill_s")
        n = pick(scene, h, "embree", "node_rays")[0]
        ms = pick(scene, h, "vk-shadowvolume", "module_stats")[-1]
        nl = max(1, len({x["light"] for x in ms.get("views", [])}))
        ratio = [y / x for x, y in zip(e, v)]
        # The module's own time: passes (submit + wait), volume, planning, decode.
        mod = [sum(m.get(k, 0) for k in ("submit_wait_ms", "volume_build_ms", "plan_ms",
                                          "readback_ms")) / 1000
               for m in pick(scene, h, "vk-shadowvolume", "module_stats")]
        print(f"| {scene} | {h:g} | {n} | {statistics.median(e):.3f} ({min(e):.3f}-{max(e):.3f}) "
              f"| {statistics.median(v):.3f} ({min(v):.3f}-{max(v):.3f}) "
              f"| {statistics.median(ratio):.1f} | {statistics.median(mod):.2f} "
              f"| {ms.get('layers_rendered')}, "
              f"{ms.get('volume_triangles', 0) // nl}, {ms.get('gpu_ms', 0) / 1000:.2f}, "
              f"{ms.get('volume_build_ms', 0) / 1000:.2f} |")

print()
print("| scene | h | render LMM (embree) s, median (min-max) | render LMM-SV (vk-shadowvolume) s |")
print("|---|---|---|---|")
for scene in ["gazebo", "park", "garden"]:
    for h in hs:
        e, v = pick(scene, h, "embree", "render_s"), pick(scene, h, "vk-shadowvolume", "render_s")
        print(f"| {scene} | {h:g} | {statistics.median(e):.2f} ({min(e):.2f}-{max(e):.2f}) "
              f"| {statistics.median(v):.2f} ({min(v):.2f}-{max(v):.2f}) |")
