/* lmm visibility-module contract, ABI version 1 (minor 5).
 *
 * A visibility module is a shared library that answers one question for the
 * renderer's `lightmesh.fill` stage: how much of point light L reaches each
 * point of a batch (the light-mesh nodes)? 1 = fully lit, 0 = blocked, values
 * between = the product of the kt of the transparent surfaces crossed.
 *
 * This header is the whole contract: plain C, no C++ types or exceptions cross
 * it. A module exports one function, lmm_module_entry_v1, returning a static
 * table (LMM_MODULE_DEFINE_ENTRY below writes it). The host checks abi_version
 * and struct_size before using anything else, loads modules with
 * dlopen(RTLD_NOW | RTLD_LOCAL) and never unloads them. Everything the host
 * knows of a module comes from its table: name and alias, capabilities, the
 * options create() takes (ABI 1.4), which of them the host fills in. See
 * backends/reference/ for a complete module in one C file.
 *
 * Lifetime: probe -> create -> set_scene -> query* -> destroy.
 * Errors: a call returning non-zero (or create returning NULL) leaves a
 * message for last_error(ctx). After a failed create, last_error(NULL) gives
 * that message to the thread that called create: keep it in thread-local
 * storage, since create may run on several threads at once.
 *
 * Threading: probe and create may be called from any thread. On one context
 * the host never runs set_scene, stats_json or destroy at the same time as
 * any other call; query runs concurrently with other queries only when the
 * module declares LMM_CAP_THREAD_SAFE_QUERY (else the host serialises it).
 * A string returned by last_error(ctx) or stats_json(ctx) stays valid until
 * the next set_scene, stats_json or destroy on that context (so a message
 * left by a failing query survives concurrent queries); last_error(NULL)'s
 * until the calling thread's next create. struct_size fields are checked
 * with >=: a later minor version may append members, and a module reads a
 * member of a host struct only when struct_size covers it.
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
/* Minor versions append members (struct_size tells which are present). */
#define LMM_MODULE_ABI_MINOR 5u
#define LMM_MODULE_ENTRY_SYMBOL "lmm_module_entry_v1"

/* Capability flags. */
enum {
  /* Handles objects with kt > 0 (multiplies their kt). Without this flag the
   * module must treat objects with kt > 0 as absent; the host then applies
   * their transmittance itself for the points the module calls lit. */
  LMM_CAP_TRANSPARENT_OCCLUDERS = 1u << 0,
  /* query() may be called from several threads at once on one context. */
  LMM_CAP_THREAD_SAFE_QUERY = 1u << 1,
  /* The module also serves the camera.depth stage: lmm_module_v1 has the
   * camera_depth call (ABI 1.2) and it is not NULL. */
  LMM_CAP_CAMERA_DEPTH = 1u << 2,
  /* The module also returns, per point, the distance to the first opaque
   * blocker: lmm_module_v1 has the query_blockers call (ABI 1.3) and it is
   * not NULL. Used by `--penumbra light` (a host without it traces them). */
  LMM_CAP_BLOCKER_DISTANCE = 1u << 3,
  /* The module takes each point's node indices with it: lmm_module_v1 has
   * the query_nodes call (ABI 1.4) and it is not NULL. For grid modules,
   * which then need not recover (i, j, k) from float coordinates (ambiguous
   * far from the origin: float keeps 24 bits). */
  LMM_CAP_NODE_INDICES = 1u << 4
};

/* Since ABI 1.4: settings the host supplies to options that declare them
 * (lmm_option_desc.host_setting), when the user's options do not name the
 * key: the host appends "key=VALUE" to the string create() gets. */
enum {
  LMM_HOST_SETTING_NONE = 0,
  /* The host's worker-thread count (`--threads`, default all cores), a
   * decimal integer >= 1. */
  LMM_HOST_SETTING_THREADS = 1
};

/* Since ABI 1.4: one key create() accepts, for `lmm modules` and for the
 * host's settings. Strings are static, NUL-terminated, one line each. */
typedef struct lmm_option_desc {
  const char* name;          /* the key of "key=value": no '=' or ',' */
  const char* type;          /* the values it takes, for users: "int >= 0", "cpu|gpu" */
  const char* default_value; /* what the module uses when the key is absent */
  const char* help;          /* what it does, one line */
  uint32_t host_setting;     /* LMM_HOST_SETTING_*: what the host fills in, NONE for none */
} lmm_option_desc;

typedef struct lmm_object_desc {
  const float* positions;    /* 3 floats per vertex, world space */
  uint32_t vertex_count;
  const uint32_t* indices;   /* 3 vertex indices per triangle */
  uint32_t triangle_count;
  float kt;                  /* transparency in [0,1]; 0 = opaque */
} lmm_object_desc;

/* Since ABI 1.5: rays the host traces for a module over its own
 * acceleration structure of the same objects, so that a ray-tracing module
 * need not build a second one (lmm_scene_desc.host_rays). Both calls may run
 * on any thread at once; points are 3 floats each; `to` is 3 floats. 0 = ok.
 *   transmittance   out[i] for the segment points[i] -> to: 0 where an
 *                   opaque surface cuts it, else the product of kt of the
 *                   transparent surfaces crossed (each once); surfaces within
 *                   tnear of the point not counted; 1 for a point at `to`.
 *   opaque_blocker  dist[i]: the distance from points[i] to the first opaque
 *                   surface (kt == 0) on the segment to `to`, surfaces within
 *                   tnear of the point not counted; INFINITY where none. */
typedef struct lmm_host_rays {
  uint32_t struct_size;      /* sizeof(lmm_host_rays) */
  void* host;                /* the first argument of both calls */
  int (*transmittance)(void* host, const float* points, uint32_t count, const float* to,
                       float tnear, float* out);
  int (*opaque_blocker)(void* host, const float* points, uint32_t count, const float* to,
                        float tnear, float* dist);
} lmm_host_rays;

typedef struct lmm_scene_desc {
  uint32_t struct_size;      /* sizeof(lmm_scene_desc) */
  uint32_t object_count;
  const lmm_object_desc* objects;
  uint32_t light_count;
  const float* light_positions; /* 3 floats per light */
  /* A length in scene units below which two points count as the same
   * (the light-mesh step h times a small factor); modules may ignore it. */
  float tolerance;
  /* Since ABI 1.1 (present when struct_size >= LMM_SCENE_DESC_SIZE_V1_1):
   * the light-mesh grid every query point is a node of: node (i, j, k) is at
   * grid_origin + grid_step * (i, j, k), 0 <= i < grid_dims[0] and so on.
   * grid_step == 0 when the points are not known to lie on a grid. GPU
   * modules use it to render node layers (rasters whose pixels are nodes). */
  double grid_origin[3];
  double grid_step;
  uint32_t grid_dims[3];
  /* Since ABI 1.5 (present when struct_size >= LMM_SCENE_DESC_SIZE_V1_5):
   * the host's rays over these objects (lmm_host_rays), or NULL. Valid until
   * the next set_scene or destroy on the context. A module may use them
   * instead of tracing its own (the `embree` module does, unless told
   * own_bvh=1); a module that ignores them is unaffected. */
  const lmm_host_rays* host_rays;
} lmm_scene_desc;

#define LMM_SCENE_DESC_SIZE_V1_0 (offsetof(lmm_scene_desc, tolerance) + sizeof(float))
#define LMM_SCENE_DESC_SIZE_V1_1 (offsetof(lmm_scene_desc, grid_dims) + 3 * sizeof(uint32_t))
#define LMM_SCENE_DESC_SIZE_V1_5 (offsetof(lmm_scene_desc, host_rays) + sizeof(void*))

/* Since ABI 1.2: the scene camera, for camera_depth. The pinhole camera of
 * shared/scene-format.md: f = normalize(look_at - eye), r = normalize(f x up),
 * u = r x f, t = tan(fov_y_deg / 2); pixel (i, j) of a w x h image, j counted
 * from the top row, is the ray from eye along
 *   f + (2 (i + 0.5) / w - 1) t (w / h) r + (1 - 2 (j + 0.5) / h) t u
 * (the host's pipeline/camera_rays.h). All in double. */
typedef struct lmm_camera_desc {
  uint32_t struct_size;      /* sizeof(lmm_camera_desc) */
  double eye[3];
  double look_at[3];
  double up[3];
  double fov_y_deg;
} lmm_camera_desc;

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
   * out[count], each in [0,1]. 0 = ok. The host's lightmesh.fill stage
   * gathers every node a frame needs first: a module without
   * LMM_CAP_THREAD_SAFE_QUERY gets them in one call per light (sorted brick
   * by brick), a thread-safe one in chunks of a few thousand from several
   * threads. Later calls (lazy fills, e.g. at mirror hits) are small. */
  int (*query)(void* ctx, uint32_t light, const float* points, uint32_t count, float* out);
  /* The last error on ctx (or of the last failed create when ctx is NULL);
   * never NULL, "" when there was none. */
  const char* (*last_error)(void* ctx);
  /* Module statistics as one JSON object (e.g. {"gpu_ms": 1.5}), valid until
   * the next set_scene, stats_json or destroy on ctx; "{}" when there are
   * none. */
  const char* (*stats_json)(void* ctx);

  /* Since ABI 1.2 (present when struct_size >= LMM_MODULE_SIZE_V1_2; used
   * only with LMM_CAP_CAMERA_DEPTH; NULL otherwise). The camera.depth stage:
   * after set_scene, the first surface each pixel-centre ray of `cam` meets,
   * every object counted (kt > 0 ones too), as object_ids[j * w + i] (index
   * into lmm_scene_desc.objects) and triangle_ids[j * w + i] (index into that
   * object's triangles), rows top to bottom; UINT32_MAX in both where the ray
   * meets nothing. The host rebuilds the hit point itself by intersecting the
   * pixel's ray with that triangle, so the module returns no depth. May
   * differ from an exact ray cast only for rays through (within float
   * rounding of) triangle edges. Serialised like query. 0 = ok. */
  int (*camera_depth)(void* ctx, const lmm_camera_desc* cam, uint32_t w, uint32_t h,
                      uint32_t* object_ids, uint32_t* triangle_ids);

  /* Since ABI 1.3 (present when struct_size >= LMM_MODULE_SIZE_V1_3; used
   * only with LMM_CAP_BLOCKER_DISTANCE; NULL otherwise). As query, writing
   * out[count] the same values, and also dist[count]: the distance from each
   * point to the first opaque surface (kt == 0) on the segment to the light,
   * hits within `tolerance` of the point not counted, as query's; INFINITY
   * where there is none (the point is lit, or only transparent surfaces lie
   * between). For penumbrae sized by the blocker's distance (the host's
   * `--penumbra light`): exact to the float precision of the module's rays is
   * enough. Serialised like query. 0 = ok. */
  int (*query_blockers)(void* ctx, uint32_t light, const float* points, uint32_t count,
                        float* out, float* dist);

  /* Since ABI 1.4 (present when struct_size >= LMM_MODULE_SIZE_V1_4). The
   * keys create() accepts, option_count of them (options may be NULL when
   * option_count is 0): `lmm modules` prints them, and the host appends
   * "key=VALUE" for an option with a host_setting the user did not give. A
   * module without them (ABI <= 1.3) gets the user's options as they are. */
  const lmm_option_desc* options;
  uint32_t option_count;
  /* Another name users may select the module by (`--visibility ALIAS`,
   * `--camera-depth ALIAS`), e.g. "gl" for gl-shadowmap; NULL for none. A
   * module's own name takes precedence over another module's alias. */
  const char* alias;
  /* As query, with nodes[3 * i .. 3 * i + 2] the indices (i, j, k) on
   * lmm_scene_desc's grid of point i, which is float(grid_origin + grid_step
   * * (i, j, k)) computed in double. Used only with LMM_CAP_NODE_INDICES and
   * only for grid nodes (grid_step > 0); other points still come by query.
   * Serialised like query. 0 = ok. */
  int (*query_nodes)(void* ctx, uint32_t light, const float* points, const int32_t* nodes,
                     uint32_t count, float* out);
} lmm_module_v1;

/* Table sizes by minor version: a 1.0/1.1 module has no camera_depth. */
#define LMM_MODULE_SIZE_V1_0 (offsetof(lmm_module_v1, stats_json) + sizeof(void*))
#define LMM_MODULE_SIZE_V1_2 (offsetof(lmm_module_v1, camera_depth) + sizeof(void*))
#define LMM_MODULE_SIZE_V1_3 (offsetof(lmm_module_v1, query_blockers) + sizeof(void*))
#define LMM_MODULE_SIZE_V1_4 (offsetof(lmm_module_v1, query_nodes) + sizeof(void*))

/* The one symbol a module exports. */
typedef const lmm_module_v1* (*lmm_module_entry_v1_fn)(void);

/* Since ABI 1.4: the export, in C and C++ alike (C linkage, default
 * visibility in a library built with hidden visibility). A module ends with
 *   static const lmm_module_v1 k_module = {.abi_version = ..., ...};
 *   LMM_MODULE_DEFINE_ENTRY(k_module)
 * (designated initializers: C99, or C++20 in declaration order). */
#if defined(_WIN32)
#define LMM_MODULE_EXPORT_ATTRIBUTE __declspec(dllexport)
#else
#define LMM_MODULE_EXPORT_ATTRIBUTE __attribute__((visibility("default")))
#endif
#ifdef __cplusplus
#define LMM_MODULE_EXPORT extern "C" LMM_MODULE_EXPORT_ATTRIBUTE
#else
#define LMM_MODULE_EXPORT LMM_MODULE_EXPORT_ATTRIBUTE
#endif
#define LMM_MODULE_DEFINE_ENTRY(table)                              \
  LMM_MODULE_EXPORT const lmm_module_v1* lmm_module_entry_v1(void); \
  LMM_MODULE_EXPORT const lmm_module_v1* lmm_module_entry_v1(void) { return &(table); }

#ifdef __cplusplus
}
#endif

#endif /* LMM_MODULE_H */
