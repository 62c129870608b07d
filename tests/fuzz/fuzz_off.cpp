// libFuzzer target: the OFF reader (core/mesh_off.cpp) on arbitrary bytes.
#include "tests/fuzz/fuzz_mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return lmm::fuzz::run_mesh(&lmm::mesh_detail::parse_off, "fuzz.off", data, size);
}
