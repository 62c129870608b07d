/* lmm visibility module "reference" 1.0.0: brute force on the CPU, in C11.
 *
 * WHAT IT COMPUTES
 *   For light L and each query point P, the fraction of L that reaches P:
 *   1 when nothing lies on the open segment P -> L, 0 when an opaque triangle
 *   (object kt == 0) crosses it, otherwise the product of the kt of every
 *   transparent crossing. Every triangle of every object is tested with a
 *   Moller-Trumbore segment/triangle test in double precision; there is no
 *   Embree and no acceleration structure.
 *   - A hit counts when its segment parameter t (P + t (L - P)) satisfies
 *     t_same < t < 1 - REF_REL_EPS, where t_same = max(tolerance / |L - P|,
 *     REF_REL_EPS): a triangle through the query point itself (within the
 *     scene tolerance) or through the light does not block.
 *   - One crossing of an object counts once: hits of the same object whose
 *     parameters are within t_same of each other (a shared edge or vertex of
 *     two of its triangles) are merged. Separate crossings multiply, so a
 *     closed transparent box crossed through gives kt * kt.
 *   - A segment lying in the plane of a triangle does not hit it (edge-on).
 *
 * PARAMETERS (create options)
 *   None. create("") succeeds; any key is an error naming the allowed keys.
 *   To add one, describe it in k_options (name, values, default, one line of
 *   help, and LMM_HOST_SETTING_THREADS if the host should fill in its thread
 *   count), raise k_option_count, and apply it in apply_option. `lmm modules`
 *   prints the table; the parser below accepts exactly its keys.
 *
 * LIMITS
 *   O(points x triangles) per query: a few thousand triangles at most. It is
 *   meant for tests (the answer every faster module must agree with) and as a
 *   template, not for production. Assumes a 64-bit size_t.
 *
 * HOW TO WRITE YOUR OWN MODULE
 *   ../lmm_module.h is the whole contract; ../README.md walks through copying
 *   this folder. In short: keep the shape of this file (one static
 *   lmm_module_v1 table, exported by LMM_MODULE_DEFINE_ENTRY as the one
 *   function lmm_module_entry_v1, every other symbol static, hidden
 *   visibility), then
 *   replace ref_set_scene (build your structure; copy what you keep, the
 *   host frees its arrays afterwards) and ref_query (answer a batch). Never
 *   let an exception, a longjmp or an abort() cross the C boundary: report
 *   errors by returning non-zero and leaving a message for last_error.
 *
 * THREADING
 *   The capabilities promise LMM_CAP_THREAD_SAFE_QUERY, so ref_query only
 *   reads the context, keeps its scratch memory local, and writes nothing
 *   shared but atomics: the statistics counters and the pointer to the last
 *   error message. Query errors point that atomic at messages that never
 *   change while queries may run (string literals, or text formatted by
 *   set_scene), so a concurrent last_error never reads a half-written
 *   buffer. create, set_scene and destroy are not called concurrently with
 *   anything else on the same context.
 */
#include <math.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lmm_module.h"

/* Relative epsilons, in units of the segment parameter and of the barycentrics. */
#define REF_REL_EPS 1e-9       /* segment ends: the floor of t_same, and t < 1 - this */
#define REF_BARY_EPS 1e-10     /* slack on edges so that a shared edge is never missed */
#define REF_PARALLEL_EPS 1e-12 /* |det| below this (relative) = segment in the plane */

/* ---- the context --------------------------------------------------------- */

typedef struct ref_triangle {
  double v0[3], e1[3], e2[3]; /* vertex 0 and the two edges from it */
  double e1_len2, e2_len2;    /* |e1|^2, |e2|^2 for the parallel test */
} ref_triangle;

typedef struct ref_object {
  size_t first, count; /* its triangles in ref_scene.triangles */
  double kt;
} ref_object;

typedef struct ref_scene {
  ref_triangle* triangles;
  ref_object* objects;
  uint32_t object_count;
  double* lights; /* 3 per light */
  uint32_t light_count;
  double tolerance;
  size_t max_transparent_triangles; /* scratch size for one transparent object */
} ref_scene;

typedef struct ref_context {
  int has_scene;
  ref_scene scene;
  _Atomic(const char*) last_error; /* "" or one of the messages below */
  char call_error[512];            /* errors of set_scene */
  char light_range_error[160];     /* formatted by set_scene, used by query */
  char stats[256];                 /* stats_json's answer */
  atomic_uint_fast64_t segment_triangle_tests, points, queries;
} ref_context;

/* The message of the last failed create on this thread (last_error(NULL)). */
static _Thread_local char g_create_error[512];

/* The keys create() accepts: none yet. C has no empty arrays, so the table
 * holds one unused entry and k_option_count says how many are real. */
static const lmm_option_desc k_options[] = {
    {"example", "int >= 0", "0", "(unused: k_option_count is 0)", LMM_HOST_SETTING_NONE},
};
enum { k_option_count = 0 };

/* ---- small helpers ----------------------------------------------------- */

static void sub3(const double a[3], const double b[3], double out[3]) {
  out[0] = a[0] - b[0];
  out[1] = a[1] - b[1];
  out[2] = a[2] - b[2];
}
static double dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static void cross3(const double a[3], const double b[3], double out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

/* printf-style argument checks where the compiler has them. */
#if defined(__GNUC__)
#define REF_PRINTF_LIKE(fmt_arg, first) __attribute__((format(printf, fmt_arg, first)))
#else
#define REF_PRINTF_LIKE(fmt_arg, first)
#endif

static void format_to(char* buf, size_t size, const char* fmt, ...) REF_PRINTF_LIKE(3, 4);
static void format_to(char* buf, size_t size, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, size, fmt, ap);
  va_end(ap);
}

static void scene_free(ref_scene* s) {
  free(s->triangles);
  free(s->objects);
  free(s->lights);
  memset(s, 0, sizeof *s);
}

/* ---- probe, create, destroy -------------------------------------------- */

static int ref_probe(char* reason, size_t reason_size) {
  if (reason && reason_size > 0)
    format_to(reason, reason_size, "brute force on the CPU, no dependencies");
  return 1;
}

/* Lists the allowed keys into buf, "none" when there are none. */
static void allowed_options_text(char* buf, size_t size) {
  format_to(buf, size, "%s", k_option_count ? "" : "none");
  /* Pointer bounds: with no options, `i < k_option_count` would warn. */
  for (const lmm_option_desc* o = k_options; o < k_options + k_option_count; ++o) {
    size_t used = strlen(buf);
    format_to(buf + used, size - used, "%s%s", o > k_options ? ", " : "", o->name);
  }
}

/* Applies one key=value pair; 0 = ok. A module with options handles them here
 * (and describes the key in k_options); this one has none to apply. */
static int apply_option(ref_context* ctx, const char* key, size_t key_len, const char* value,
                        size_t value_len) {
  (void)ctx;
  (void)key;
  (void)key_len;
  (void)value;
  (void)value_len;
  return 0;
}

/* Parses "key=value,key=value" (empty items are skipped); 0 = ok. */
static int parse_options(ref_context* ctx, const char* options) {
  char allowed[256];
  allowed_options_text(allowed, sizeof allowed);
  const char* item = options ? options : "";
  while (*item) {
    size_t len = strcspn(item, ",");
    if (len > 0) {
      const char* eq = memchr(item, '=', len);
      size_t key_len = eq ? (size_t)(eq - item) : len;
      int known = 0;
      for (const lmm_option_desc* o = k_options; o < k_options + k_option_count; ++o)
        if (strlen(o->name) == key_len && memcmp(o->name, item, key_len) == 0) known = 1;
      if (!known) {
        format_to(g_create_error, sizeof g_create_error,
                  "create: unknown option '%.*s' in \"%s\" (allowed keys: %s)", (int)key_len, item,
                  options, allowed);
        return 1;
      }
      if (!eq) {
        format_to(g_create_error, sizeof g_create_error,
                  "create: option '%.*s' has no value (expected key=value)", (int)len, item);
        return 1;
      }
      if (apply_option(ctx, item, key_len, eq + 1, len - key_len - 1) != 0) return 1;
    }
    item += len;
    if (*item == ',') ++item;
  }
  return 0;
}

static void ref_destroy(void* vctx) {
  ref_context* ctx = vctx;
  if (!ctx) return;
  scene_free(&ctx->scene);
  free(ctx);
}

static void* ref_create(const char* options) {
  g_create_error[0] = '\0';
  ref_context* ctx = calloc(1, sizeof *ctx);
  if (!ctx) {
    format_to(g_create_error, sizeof g_create_error, "create: out of memory");
    return NULL;
  }
  atomic_init(&ctx->last_error, "");
  atomic_init(&ctx->segment_triangle_tests, 0);
  atomic_init(&ctx->points, 0);
  atomic_init(&ctx->queries, 0);
  if (parse_options(ctx, options) != 0) {
    ref_destroy(ctx);
    return NULL;
  }
  return ctx;
}

/* ---- set_scene ------------------------------------------------------------ */

static int scene_error(ref_context* ctx, const char* fmt, ...) REF_PRINTF_LIKE(2, 3);
static int scene_error(ref_context* ctx, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(ctx->call_error, sizeof ctx->call_error, fmt, ap);
  va_end(ap);
  atomic_store(&ctx->last_error, ctx->call_error);
  return 1;
}

/* Validates everything, then builds the new scene; on failure the previous
 * scene (if any) stays in place. */
static int ref_set_scene(void* vctx, const lmm_scene_desc* desc) {
  ref_context* ctx = vctx;
  if (!ctx) return 1;
  if (!desc) return scene_error(ctx, "set_scene: scene is NULL");
  /* An older host's struct is smaller; this module reads ABI 1.0's members
   * only (it needs no grid), so any 1.x host will do. */
  if (desc->struct_size < LMM_SCENE_DESC_SIZE_V1_0)
    return scene_error(ctx,
                       "set_scene: struct_size %u is smaller than ABI 1.0's lmm_scene_desc "
                       "(%zu)",
                       (unsigned)desc->struct_size, (size_t)LMM_SCENE_DESC_SIZE_V1_0);
  if (desc->object_count > 0 && !desc->objects)
    return scene_error(ctx, "set_scene: objects is NULL but object_count is %u",
                       (unsigned)desc->object_count);
  if (desc->light_count > 0 && !desc->light_positions)
    return scene_error(ctx, "set_scene: light_positions is NULL but light_count is %u",
                       (unsigned)desc->light_count);
  if (!(desc->tolerance >= 0.0f) || !isfinite(desc->tolerance))
    return scene_error(ctx, "set_scene: tolerance %g is not a finite length >= 0",
                       (double)desc->tolerance);

  size_t total = 0;
  for (uint32_t o = 0; o < desc->object_count; ++o) {
    const lmm_object_desc* od = &desc->objects[o];
    if (!(od->kt >= 0.0f && od->kt <= 1.0f))
      return scene_error(ctx, "set_scene: object %u: kt %g is outside [0,1]", (unsigned)o,
                         (double)od->kt);
    if (od->vertex_count > 0 && !od->positions)
      return scene_error(ctx, "set_scene: object %u: positions is NULL but vertex_count is %u",
                         (unsigned)o, (unsigned)od->vertex_count);
    if (od->triangle_count > 0 && !od->indices)
      return scene_error(ctx, "set_scene: object %u: indices is NULL but triangle_count is %u",
                         (unsigned)o, (unsigned)od->triangle_count);
    for (uint32_t t = 0; t < od->triangle_count; ++t)
      for (int k = 0; k < 3; ++k) {
        uint32_t vi = od->indices[3 * (size_t)t + (size_t)k];
        if (vi >= od->vertex_count)
          return scene_error(ctx,
                             "set_scene: object %u triangle %u: vertex index %u out of range "
                             "(the object has %u vertices)",
                             (unsigned)o, (unsigned)t, (unsigned)vi, (unsigned)od->vertex_count);
      }
    total += od->triangle_count;
  }
  if (total > SIZE_MAX / sizeof(ref_triangle))
    return scene_error(ctx, "set_scene: too many triangles (%zu)", total);

  ref_scene s;
  memset(&s, 0, sizeof s);
  s.object_count = desc->object_count;
  s.light_count = desc->light_count;
  s.tolerance = (double)desc->tolerance;
  s.triangles = malloc((total ? total : 1) * sizeof *s.triangles);
  s.objects = malloc((s.object_count ? s.object_count : 1) * sizeof *s.objects);
  s.lights = malloc((s.light_count ? 3 * (size_t)s.light_count : 1) * sizeof *s.lights);
  if (!s.triangles || !s.objects || !s.lights) {
    scene_free(&s);
    return scene_error(ctx, "set_scene: out of memory for %zu triangles", total);
  }

  size_t next = 0;
  for (uint32_t o = 0; o < desc->object_count; ++o) {
    const lmm_object_desc* od = &desc->objects[o];
    ref_object* obj = &s.objects[o];
    obj->first = next;
    obj->count = od->triangle_count;
    obj->kt = (double)od->kt;
#ifdef REF_OPAQUE_ONLY
    /* Test build without LMM_CAP_TRANSPARENT_OCCLUDERS: the contract says
     * such a module treats transparent objects as absent. */
    if (obj->kt > 0.0) obj->count = 0;
#endif
    if (obj->kt > 0.0 && obj->count > s.max_transparent_triangles)
      s.max_transparent_triangles = obj->count;
    for (uint32_t t = 0; t < od->triangle_count; ++t) {
      double v[3][3];
      for (int k = 0; k < 3; ++k) {
        const float* p = od->positions + 3 * (size_t)od->indices[3 * (size_t)t + (size_t)k];
        v[k][0] = (double)p[0];
        v[k][1] = (double)p[1];
        v[k][2] = (double)p[2];
      }
      ref_triangle* tri = &s.triangles[next++];
      memcpy(tri->v0, v[0], sizeof tri->v0);
      sub3(v[1], v[0], tri->e1);
      sub3(v[2], v[0], tri->e2);
      tri->e1_len2 = dot3(tri->e1, tri->e1);
      tri->e2_len2 = dot3(tri->e2, tri->e2);
    }
  }
  for (size_t i = 0; i < 3 * (size_t)s.light_count; ++i)
    s.lights[i] = (double)desc->light_positions[i];

  scene_free(&ctx->scene);
  ctx->scene = s;
  ctx->has_scene = 1;
  /* A new scene clears the last error; only then may the messages change. */
  atomic_store(&ctx->last_error, "");
  format_to(ctx->light_range_error, sizeof ctx->light_range_error,
            "query: light index out of range (the scene has %u light%s)", (unsigned)s.light_count,
            s.light_count == 1 ? "" : "s");
  return 0;
}

/* ---- query ---------------------------------------------------------------- */

/* Moller-Trumbore on the segment p + t d: 1 and *t_hit when the triangle is
 * crossed at t_lo < t < t_hi. Edge-on (parallel) triangles are not hit. */
static int segment_hits_triangle(const double p[3], const double d[3], double d_len2,
                                 const ref_triangle* tri, double t_lo, double t_hi, double* t_hit) {
  double pvec[3], s[3], q[3];
  cross3(d, tri->e2, pvec);
  double det = dot3(tri->e1, pvec);
  if (det * det <= REF_PARALLEL_EPS * REF_PARALLEL_EPS * tri->e1_len2 * tri->e2_len2 * d_len2)
    return 0;
  double inv = 1.0 / det;
  sub3(p, tri->v0, s);
  double u = dot3(s, pvec) * inv;
  if (u < -REF_BARY_EPS || u > 1.0 + REF_BARY_EPS) return 0;
  cross3(s, tri->e1, q);
  double v = dot3(d, q) * inv;
  if (v < -REF_BARY_EPS || u + v > 1.0 + REF_BARY_EPS) return 0;
  double t = dot3(tri->e2, q) * inv;
  if (!(t > t_lo && t < t_hi)) return 0;
  *t_hit = t;
  return 1;
}

static int compare_doubles(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

/* Visibility of light position `l` from `p`. `scratch` holds
 * max_transparent_triangles doubles; `tests` counts segment/triangle tests. */
static double visibility(const ref_scene* s, const double p[3], const double l[3], double* scratch,
                         uint64_t* tests) {
  double d[3];
  sub3(l, p, d);
  double d_len2 = dot3(d, d);
  if (d_len2 == 0.0) return 1.0; /* the point is the light */
  double t_same = s->tolerance / sqrt(d_len2);
  if (t_same < REF_REL_EPS) t_same = REF_REL_EPS;
  double t_hi = 1.0 - REF_REL_EPS;
  if (t_same >= t_hi) return 1.0; /* the point is within tolerance of the light */

  double vis = 1.0;
  for (uint32_t o = 0; o < s->object_count && vis > 0.0; ++o) {
    const ref_object* obj = &s->objects[o];
    size_t hits = 0;
    for (size_t i = 0; i < obj->count; ++i) {
      double t;
      ++*tests;
      if (!segment_hits_triangle(p, d, d_len2, &s->triangles[obj->first + i], t_same, t_hi, &t))
        continue;
      if (obj->kt == 0.0) return 0.0; /* opaque: done */
      scratch[hits++] = t;
    }
    if (hits == 0) continue;
    /* One factor kt per crossing: merge hits within t_same (shared edges). */
    qsort(scratch, hits, sizeof *scratch, compare_doubles);
    double start = scratch[0];
    vis *= obj->kt;
    for (size_t i = 1; i < hits; ++i)
      if (scratch[i] - start > t_same) {
        start = scratch[i];
        vis *= obj->kt;
      }
  }
  return vis;
}

#ifndef REF_OPAQUE_ONLY
/* Distance from p to the first opaque triangle on the segment to l, with the
 * bounds of visibility(); INFINITY when none. Every opaque triangle is
 * tested: the closest one, not the first found. */
static double opaque_distance(const ref_scene* s, const double p[3], const double l[3],
                              uint64_t* tests) {
  double d[3];
  sub3(l, p, d);
  double d_len2 = dot3(d, d);
  if (d_len2 == 0.0) return INFINITY;
  double t_same = s->tolerance / sqrt(d_len2);
  if (t_same < REF_REL_EPS) t_same = REF_REL_EPS;
  double t_hi = 1.0 - REF_REL_EPS, best = INFINITY;
  for (uint32_t o = 0; o < s->object_count; ++o) {
    const ref_object* obj = &s->objects[o];
    if (obj->kt != 0.0) continue;
    for (size_t i = 0; i < obj->count; ++i) {
      double t;
      ++*tests;
      if (segment_hits_triangle(p, d, d_len2, &s->triangles[obj->first + i], t_same, t_hi, &t) &&
          t < best)
        best = t;
    }
  }
  return best == INFINITY ? INFINITY : best * sqrt(d_len2);
}

static int ref_query(void* vctx, uint32_t light, const float* points, uint32_t count, float* out);

/* query, then the blocker's distance where a point is in shadow (v == 0). */
static int ref_query_blockers(void* vctx, uint32_t light, const float* points, uint32_t count,
                              float* out, float* dist) {
  ref_context* ctx = vctx;
  if (!ctx) return 1;
  if (count > 0 && !dist) {
    atomic_store(&ctx->last_error, "query_blockers: dist is NULL with count > 0");
    return 1;
  }
  int rc = ref_query(vctx, light, points, count, out);
  if (rc) return rc;
  const ref_scene* s = &ctx->scene;
  const double* l = &s->lights[3 * (size_t)light];
  uint64_t tests = 0;
  for (uint32_t i = 0; i < count; ++i) {
    const float* pf = points + 3 * (size_t)i;
    const double p[3] = {(double)pf[0], (double)pf[1], (double)pf[2]};
    dist[i] = out[i] > 0.0f ? INFINITY : (float)opaque_distance(s, p, l, &tests);
  }
  atomic_fetch_add(&ctx->segment_triangle_tests, tests);
  return 0;
}
#endif

static int ref_query(void* vctx, uint32_t light, const float* points, uint32_t count, float* out) {
  ref_context* ctx = vctx;
  if (!ctx) return 1;
  if (!ctx->has_scene) {
    atomic_store(&ctx->last_error, "query: no scene (call set_scene first)");
    return 1;
  }
  const ref_scene* s = &ctx->scene;
  if (light >= s->light_count) {
    atomic_store(&ctx->last_error, ctx->light_range_error);
    return 1;
  }
  if (count == 0) return 0;
  if (!points || !out) {
    atomic_store(&ctx->last_error, "query: points or out is NULL with count > 0");
    return 1;
  }
  double* scratch = NULL;
  if (s->max_transparent_triangles > 0) {
    scratch = malloc(s->max_transparent_triangles * sizeof *scratch);
    if (!scratch) {
      atomic_store(&ctx->last_error, "query: out of memory for the scratch buffer");
      return 1;
    }
  }
  const double* l = &s->lights[3 * (size_t)light];
  uint64_t tests = 0;
  for (uint32_t i = 0; i < count; ++i) {
    const float* pf = points + 3 * (size_t)i;
    const double p[3] = {(double)pf[0], (double)pf[1], (double)pf[2]};
    double v = visibility(s, p, l, scratch, &tests);
    out[i] = v <= 0.0 ? 0.0f : v >= 1.0 ? 1.0f : (float)v;
  }
  free(scratch);
  atomic_fetch_add(&ctx->segment_triangle_tests, tests);
  atomic_fetch_add(&ctx->points, count);
  atomic_fetch_add(&ctx->queries, 1);
  return 0;
}

/* ---- last_error, stats_json, the table -------------------------------------- */

static const char* ref_last_error(void* vctx) {
  ref_context* ctx = vctx;
  return ctx ? atomic_load(&ctx->last_error) : g_create_error;
}

static const char* ref_stats_json(void* vctx) {
  ref_context* ctx = vctx;
  if (!ctx) return "{}";
  format_to(ctx->stats, sizeof ctx->stats,
            "{\"segment_triangle_tests\": %llu, \"points\": %llu, \"queries\": %llu}",
            (unsigned long long)atomic_load(&ctx->segment_triangle_tests),
            (unsigned long long)atomic_load(&ctx->points),
            (unsigned long long)atomic_load(&ctx->queries));
  return ctx->stats;
}

static const lmm_module_v1 k_module = {
    .abi_version = LMM_MODULE_ABI_VERSION,
    .struct_size = (uint32_t)sizeof(lmm_module_v1),
#ifdef REF_OPAQUE_ONLY
    .name = "reference-opaque",
    .version = "1.0.0",
    .description = "test build of the reference module that ignores transparent objects",
    .capabilities = LMM_CAP_THREAD_SAFE_QUERY,
#else
    .name = "reference",
    .version = "1.0.0",
    .description = "brute-force CPU reference, O(points x triangles): for tests and as a template",
    .capabilities =
        LMM_CAP_TRANSPARENT_OCCLUDERS | LMM_CAP_THREAD_SAFE_QUERY | LMM_CAP_BLOCKER_DISTANCE,
#endif
    .probe = ref_probe,
    .create = ref_create,
    .destroy = ref_destroy,
    .set_scene = ref_set_scene,
    .query = ref_query,
    .last_error = ref_last_error,
    .stats_json = ref_stats_json,
#ifndef REF_OPAQUE_ONLY
    .query_blockers = ref_query_blockers,
#endif
    .options = k_options,
    .option_count = k_option_count,
    .alias = NULL,
    .query_nodes = NULL, /* a grid module would take the node indices here */
};

/* The one exported symbol, lmm_module_entry_v1. */
LMM_MODULE_DEFINE_ENTRY(k_module)

_Static_assert(_Generic(&lmm_module_entry_v1, lmm_module_entry_v1_fn : 1, default : 0),
               "lmm_module_entry_v1 must have the type lmm_module_entry_v1_fn");
