#!/bin/sh
# lightmesh.fill with --visibility embree against gl-shadowmap, side by side:
# for each repetition every variant renders the same scene back to back, so
# all see the same machine load. Prints one line per run (docs/lmm-sm.md).
#   backends/gl_shadowmap/bench_fill.sh SCENE SIZE H REPS [VARIANTS]
# VARIANTS: space-separated MODULE[:OPTIONS], default "embree gl-shadowmap",
# e.g. "embree gl-shadowmap:edge_rays=0 gl-shadowmap:edge_rays=1".
set -e
scene=$1 size=$2 h=$3 reps=$4 variants=${5:-"embree gl-shadowmap"}
lmm=build/release/bin/lmm
tmp=$(mktemp -d)
for r in $(seq "$reps"); do
  for var in $variants; do
    v=${var%%:*} o=""
    [ "$v" != "$var" ] && o=${var#*:}
    "$lmm" render "scenes/$scene.json" -o "$tmp/$v.png" --size "${size}x${size}" --h "$h" \
      --r-over-h 2.1 --method lmm --visibility "$v" --threads 2 -q --stats-json "$tmp/s.json" \
      ${o:+--module-options "$o"}
    python3 - "$tmp/s.json" "$scene" "$size" "$h" "$var" "$r" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
st = j["stages"] if isinstance(j["stages"], dict) else {s["name"]: s["seconds"] for s in j["stages"]}
ms = j["lightmesh"]["module_stats"]
sh = ms.get("shadow", {})
print(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5], sys.argv[6],
      "setup %.3f fill %.3f shade %.3f" % (st["lightmesh.setup"], st["lightmesh.fill"], st["shade"]),
      "nodes %d" % j["lightmesh"]["node_rays"],
      ("gl query_ms %.1f gpu_ms %.1f readback_ms %.1f cull_ms %.1f faces %d edge_rays %d edge_ms %.1f" %
       (sh["query_ms"], sh["gpu_ms"], sh["readback_ms"], sh["cull_ms"], sh["faces_rendered"],
        sh.get("edge_rays", 0), sh.get("edge_ms", 0))) if sh else "")
PY
  done
done
rm -rf "$tmp"
