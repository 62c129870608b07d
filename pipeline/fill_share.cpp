// LightMeshMethod::fill's exchanges in a distributed render (pipeline/peers.h):
// the claimed nodes of a light go to every process, and the values of each
// batch from the process that computed it to all the others.
#include <cstring>

#include "pipeline/lightmesh_method.h"

namespace lmm {

namespace {

template <class T>
std::string to_bytes(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

template <class T>
void append_from_bytes(const std::string& s, std::vector<T>& out) {
  const size_t n = s.size() / sizeof(T), at = out.size();
  out.resize(at + n);
  std::memcpy(static_cast<void*>(out.data() + at), s.data(), n * sizeof(T));
}

}  // namespace

std::vector<glm::ivec3> LightMeshMethod::share_claims(FillShare& share,
                                                      const std::vector<glm::ivec3>& mine) const {
  const std::vector<std::string> all = share.peers->all_gather(to_bytes(mine));
  std::vector<glm::ivec3> nodes;
  for (const std::string& s : all) append_from_bytes(s, nodes);
  share.claimed += mine.size();
  share.claimed_all += nodes.size();
  return nodes;
}

void LightMeshMethod::share_values(FillShare& share, int l, const std::vector<glm::ivec3>& nodes,
                                   size_t batch, int64_t first_batch) const {
  const int size = share.peers->size(), rank = share.peers->rank();
  const size_t batches = (nodes.size() + batch - 1) / batch;
  auto owner = [&](size_t i) { return int((first_batch + int64_t(i)) % size); };
  NodeStore& store = *stores_[size_t(l)];
  // This process's batches, in order: the values as stored (after the
  // host's transparency and the store's encoding), which the others store.
  std::vector<float> values;
  for (size_t i = 0; i < batches; ++i) {
    if (owner(i) != rank) continue;
    for (size_t k = i * batch; k < std::min(nodes.size(), (i + 1) * batch); ++k)
      values.push_back(store.value(store.state(nodes[k])));
  }
  share.computed += values.size();
  share.distinct += nodes.size();
  const std::vector<std::string> all = share.peers->all_gather(to_bytes(values));
  std::vector<size_t> at(size_t(size), 0);
  for (size_t i = 0; i < batches; ++i) {
    const int r = owner(i);
    if (r == rank) continue;
    const float* v = reinterpret_cast<const float*>(all[size_t(r)].data());
    for (size_t k = i * batch; k < std::min(nodes.size(), (i + 1) * batch); ++k)
      store.set(nodes[k], v[at[size_t(r)]++]);
  }
  share.next_batch = first_batch + int64_t(batches);
}

}  // namespace lmm
