// The blocker distances of a query's nodes in shadow, for every place that
// has node values and traces the blockers itself: the `embree` and
// `gl-shadowmap` modules' query_blockers and the host's bricks for modules
// without them (pipeline/penumbra.cpp). A node is in shadow where its value
// is not > 0 (NaN included); only those are traced, gathered in the order
// given, so that neighbours share packets, and their distances are
// scattered back; every other node gets INFINITY (no blocker).
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>

namespace lmm {

// trace(xs, m, ds): the m gathered nodes (3 floats each) into ds[m]; false
// if it failed. Returns trace's answer (true when no node is in shadow);
// `traced`, if given, the nodes traced.
template <class Trace>
bool dark_node_blockers(const float* points, uint32_t count, const float* vis, float* dist,
                        Trace&& trace, uint32_t* traced = nullptr) {
  thread_local std::vector<float> xs, ds;
  thread_local std::vector<uint32_t> at;
  xs.clear(), at.clear();
  for (uint32_t i = 0; i < count; ++i) {
    dist[i] = INFINITY;
    if (vis[i] > 0.0f) continue;
    xs.insert(xs.end(), {points[3 * i], points[3 * i + 1], points[3 * i + 2]});
    at.push_back(i);
  }
  const uint32_t m = uint32_t(at.size());
  if (traced) *traced = m;
  if (m == 0) return true;
  ds.resize(m);
  if (!trace(xs.data(), m, ds.data())) return false;
  for (uint32_t j = 0; j < m; ++j) dist[at[j]] = ds[j];
  return true;
}

}  // namespace lmm
