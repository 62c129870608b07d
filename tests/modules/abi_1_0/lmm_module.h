/* TEST FIXTURE: backends/lmm_module.h as it was at commit 2172352, for
 * tests/modules/old_reference_module.c (a module built from an old header). */
/* lmm visibility-module contract, ABI version 1.
 *
 * A visibility module is a shared library that answers one question for the
 * renderer's `lightmesh.fill` stage: how much of point light L reaches each
 * point of a batch (the light-mesh nodes)? 1 = fully lit, 0 = blocked, values
 * between = the product of the kt of the transparent surfaces crossed.
 *
 * This header is the whole contract: plain C, no C++ types or exceptions cross
 * it. A module exports one function, lmm_module_entry_v1, returning a static
 * table. The host checks abi_version and struct_size before using anything
 * else, loads modules with dlopen(RTLD_NOW | RTLD_LOCAL) and never unloads
 * them. See backends/reference/ for a complete module in one C file.
 *
 * Lifetime: probe -> create -> set_scene -> query* -> destroy.
 * Errors: a call returning non-zero (or create returning NULL) leaves a
 * message for last_error(ctx) (last_error(NULL) after a failed create).
 *
 * Threading: probe and create may be called from any thread. On one context
 * the host never runs set_scene, stats_json or destroy at the same time as
 * any other call; query runs concurrently with other queries only when the
 * module declares LMM_CAP_THREAD_SAFE_QUERY (else the host serialises it).
 * A string returned by last_error or stats_json stays valid until the next
 * set_scene, stats_json or destroy on that context (so a message left by a
 * failing query survives concurrent queries). struct_size fields are checked
 * with >=: a later minor version may append members.
 * Transparency: kt is applied once per surface crossing; a module must not
 * count hits within `tolerance` of the query point, nor at the light itself.
 */
#ifndef LMM_MODULE_H
#define LMM_MODULE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define LMM_MODULE_ABI_VERSION 1u
#define LMM_MODULE_ENTRY_SYMBOL "lmm_module_entry_v1"

/* Capability flags. */
enum {
  /* Handles objects with kt > 0 (multiplies their kt). Without this flag the
   * module must treat objects with kt > 0 as absent; the host then applies
   * their transmittance itself for the points the module calls lit. */
  LMM_CAP_TRANSPARENT_OCCLUDERS = 1u << 0,
  /* query() may be called from several threads at once on one context. */
  LMM_CAP_THREAD_SAFE_QUERY = 1u << 1,
  /* The module can also serve the camera.depth stage (reserved for GL). */
  LMM_CAP_CAMERA_DEPTH = 1u << 2
};

typedef struct lmm_object_desc {
  const float* positions;    /* 3 floats per vertex, world space */
  uint32_t vertex_count;
  const uint32_t* indices;   /* 3 vertex indices per triangle */
  uint32_t triangle_count;
  float kt;                  /* transparency in [0,1]; 0 = opaque */
} lmm_object_desc;

typedef struct lmm_scene_desc {
  uint32_t struct_size;      /* sizeof(lmm_scene_desc) */
  uint32_t object_count;
  const lmm_object_desc* objects;
  uint32_t light_count;
  const float* light_positions; /* 3 floats per light */
  /* A length in scene units below which two points count as the same
   * (the light-mesh step h times a small factor); modules may ignore it. */
  float tolerance;
} lmm_scene_desc;

typedef struct lmm_module_v1 {
  uint32_t abi_version;      /* LMM_MODULE_ABI_VERSION */
  uint32_t struct_size;      /* sizeof(lmm_module_v1) */
  const char* name;          /* short name users select, e.g. "embree" */
  const char* version;       /* the module's own version, e.g. "1.0.0" */
  const char* description;   /* one line for `lmm modules` */
  uint32_t capabilities;     /* LMM_CAP_* */

  /* 1 if the module can run here. Otherwise 0, and `reason` (NUL-terminated,
   * at most reason_size bytes) says why in words a user can act on. On
   * success `reason` may describe what was found (e.g. the GPU). */
  int (*probe)(char* reason, size_t reason_size);
  /* `options` is a NUL-terminated "key=value,key=value" string, may be "". */
  void* (*create)(const char* options);
  void (*destroy)(void* ctx);
  /* Copies what it needs: the arrays may be freed after it returns. 0 = ok. */
  int (*set_scene)(void* ctx, const lmm_scene_desc* scene);
  /* Visibility of light `light` from `count` points (3 floats each) into
   * out[count], each in [0,1]. 0 = ok. */
  int (*query)(void* ctx, uint32_t light, const float* points, uint32_t count, float* out);
  /* The last error on ctx (or of the last failed create when ctx is NULL);
   * never NULL, "" when there was none. */
  const char* (*last_error)(void* ctx);
  /* Module statistics as one JSON object (e.g. {"gpu_ms": 1.5}), valid until
   * the next call on ctx; "{}" when there are none. */
  const char* (*stats_json)(void* ctx);
} lmm_module_v1;

/* The one symbol a module exports. */
typedef const lmm_module_v1* (*lmm_module_entry_v1_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* LMM_MODULE_H */
