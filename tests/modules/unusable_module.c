/* Test fixture: a well-formed module whose probe says it cannot run here. */
#include <stdio.h>

#include "backends/lmm_module.h"

static int probe(char* reason, size_t size) {
  snprintf(reason, size, "no frobnicator found; install one or use embree");
  return 0;
}
static void* create(const char* o) { (void)o; return 0; }
static void destroy(void* c) { (void)c; }
static int set_scene(void* c, const lmm_scene_desc* s) { (void)c; (void)s; return 1; }
static int query(void* c, uint32_t l, const float* p, uint32_t n, float* o) {
  (void)c; (void)l; (void)p; (void)n; (void)o;
  return 1;
}
static const char* last_error(void* c) { (void)c; return "unusable"; }
static const char* stats_json(void* c) { (void)c; return "{}"; }

static const lmm_module_v1 kTable = {LMM_MODULE_ABI_VERSION, sizeof(lmm_module_v1), "unusable", "0.1",
                                     "test fixture", 0, probe, create, destroy, set_scene, query,
                                     last_error, stats_json};

__attribute__((visibility("default"))) const lmm_module_v1* lmm_module_entry_v1(void) {
  return &kTable;
}
