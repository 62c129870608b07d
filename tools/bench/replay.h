// Benchmarks: each stage's Embree queries replayed alone after a render, the
// floor its own code sits on (`lmm render --replay-fill --replay-shade`, and
// every repetition of the bench's lmm rows). The ratio stage time / replay
// time says how much of a stage is ours rather than Embree's.
//   fill_replay  {embree_s, fill_s, rays, ratio}: the lightmesh.fill stage's
//                segment rays (LightMeshMethod::replay_fill); lmm with fixed
//                penumbrae only
//   shade_replay {embree_s, shade_s, rays, ratio}: the shade stage's queries,
//                logged while shading every tile again (untimed)
// Limits: one process's render (not under mpirun); the shade log misses the
// few lazy nodes the first pass filled (known by the second).
#pragma once
#include "pipeline/render.h"

namespace lmm::bench {

// The RenderOptions::after_render hook adding the entries asked for.
std::function<void(const FinishedRender&, RenderStats&)> replay_stages(bool fill, bool shade);

}  // namespace lmm::bench
