// See shade_points.h.
#include "pipeline/shade_points.h"

#include <algorithm>
#include <vector>

#include "pipeline/shade_block.h"

namespace lmm {

void shade_points(const Tracer& tracer, const LightMeshMethod* lmm, int n, const SurfacePoint* sp,
                  const glm::vec3* dir, const uint8_t* need, glm::vec3* color, RayCounters& rc) {
  if (n <= 0) return;
  const size_t nl = tracer.scene().lights.size();
  thread_local std::vector<float> S, qS;
  thread_local std::vector<uint8_t> qneed;
  S.resize(16 * nl), qS.resize(16 * nl), qneed.resize(16 * nl);
  if (lmm) {
    // Only points that need S_l (kd != 0, a light in front) have sets;
    // when all do (the usual case) they are passed as they are.
    int idx[16], nq = 0;
    for (int k = 0; k < n; ++k)
      if (std::any_of(&need[k * nl], &need[(k + 1) * nl], [](uint8_t v) { return v != 0; }))
        idx[nq++] = k;
    if (nq == n) {
      lmm->visibility_block(sp, n, need, S.data(), rc);
    } else if (nq) {
      SurfacePoint q[16];
      for (int j = 0; j < nq; ++j) {
        q[j] = sp[idx[j]];
        std::copy(&need[idx[j] * nl], &need[(idx[j] + 1) * nl], &qneed[j * nl]);
      }
      lmm->visibility_block(q, nq, qneed.data(), qS.data(), rc);
      for (int j = 0; j < nq; ++j) std::copy(&qS[j * nl], &qS[(j + 1) * nl], &S[idx[j] * nl]);
    }
    shade_block_lmm(tracer, *lmm, n, sp, dir, need, S.data(), color, rc);
    return;
  }
  tracer.block_visibility(sp, n, need, S.data(), rc);
  if (tracer.policy().batches_secondaries()) {
    shade_block_batched(tracer, n, sp, dir, need, S.data(), color, rc);
    return;
  }
  for (int k = 0; k < n; ++k)
    color[k] = tracer.shade_point(sp[k], dir[k], 0, &need[k * nl], &S[k * nl], rc);
}

}  // namespace lmm
