// Bounds on scene values, chosen so that every value the loader accepts can
// be traced by Embree's float kernels and shaded to finite pixels (the
// derivation is in docs/input-limits.md). The loader refuses anything beyond
// them with the key's JSON path.
#pragma once

namespace lmm {

// |x|, |y|, |z| of every vertex (after its transform), light, camera eye and
// look_at. Embree's float triangle test forms products of three coordinate
// differences (about 42·B³ for coordinates within ±B), which must stay below
// float's 3.4e38: B < 2e12. 1e12 keeps a margin for the ray offsets.
inline constexpr double kMaxCoordinate = 1e12;

// Every colour component (kd, ka, ks, intensity, ambient, background): with
// each below 1e9, a local term (ka·kd·A + Σ kd·I) stays below 1e19 per light.
inline constexpr double kMaxColour = 1e9;

// Index of refraction: Snell's law squares η = ior or 1/ior in float, and
// 1e4² keeps it far from overflow.
inline constexpr double kMinIor = 1e-4;
inline constexpr double kMaxIor = 1e4;

// Nesting of arrays and objects in a scene file: real scenes use 6 levels;
// nlohmann's value tree and our readers recurse once per level.
inline constexpr int kMaxJsonDepth = 64;

// Ray-tree branches whose product of ks (largest channel) and kt along the
// path falls below this are not traced (docs/input-limits.md).
inline constexpr float kMinRayWeight = 1.0f / (1 << 20);

}  // namespace lmm
