// libFuzzer target: the PLY reader (core/mesh_ply.cpp) on arbitrary bytes.
#include "tests/fuzz/fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return lmm::fuzz::run_mesh(&lmm::mesh_detail::parse_ply, "fuzz.ply", data, size);
}
