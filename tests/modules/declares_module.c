/* Test fixture: an ABI 1.4 module that declares an alias and options, one of
 * them filled in by the host (its thread count). Every point is lit; create()
 * keeps the option string it got and stats_json reports it, so a test sees
 * what the host passed. Built twice: with BAD_OPTION_NAME its table declares
 * an option named "a=b", which the host must refuse to load. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "backends/lmm_module.h"

typedef struct {
  char options[256];
  char stats[320];
} ctx_t;

static _Thread_local char g_error[128];

static int probe(char* reason, size_t size) {
  snprintf(reason, size, "always");
  return 1;
}
static void* create(const char* o) {
  ctx_t* c = calloc(1, sizeof *c);
  if (!c) {
    snprintf(g_error, sizeof g_error, "out of memory");
    return NULL;
  }
  snprintf(c->options, sizeof c->options, "%s", o ? o : "");
  return c;
}
static void destroy(void* c) {
  free(c);
}
static int set_scene(void* c, const lmm_scene_desc* s) {
  (void)c;
  return s ? 0 : 1;
}
static int query(void* c, uint32_t l, const float* p, uint32_t n, float* out) {
  (void)c;
  (void)l;
  (void)p;
  for (uint32_t i = 0; i < n; ++i) out[i] = 1.0f;
  return 0;
}
static const char* last_error(void* c) {
  return c ? "" : g_error;
}
static const char* stats_json(void* vc) {
  ctx_t* c = vc;
  snprintf(c->stats, sizeof c->stats, "{\"create_options\": \"%s\"}", c->options);
  return c->stats;
}

static const lmm_option_desc k_options[] = {
#ifdef BAD_OPTION_NAME
    {"a=b", "int", "0", "a name the host cannot pass", LMM_HOST_SETTING_NONE},
#endif
    {"workers", "int >= 1", "1", "threads (the host gives its own count)",
     LMM_HOST_SETTING_THREADS},
    {"mode", "fast|exact", "exact", "an option the host leaves alone", LMM_HOST_SETTING_NONE},
};

static const lmm_module_v1 k_module = {
    .abi_version = LMM_MODULE_ABI_VERSION,
    .struct_size = sizeof(lmm_module_v1),
    .name = "declares",
    .version = "0.1",
    .description = "test fixture: options, a host setting and an alias",
    .capabilities = LMM_CAP_TRANSPARENT_OCCLUDERS,
    .probe = probe,
    .create = create,
    .destroy = destroy,
    .set_scene = set_scene,
    .query = query,
    .last_error = last_error,
    .stats_json = stats_json,
    .options = k_options,
    .option_count = sizeof k_options / sizeof k_options[0],
    /* Another module's name: a name must win over an alias. */
    .alias = "embree",
};

LMM_MODULE_DEFINE_ENTRY(k_module)
