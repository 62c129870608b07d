// The host's Embree scene: one triangle geometry per object (geomID = object
// index), robust intersection, and an occlusion filter on transparent objects
// so that occlusion queries see opaque geometry only. Transparent objects also
// get a small scene of their own, walked hit by hit to multiply their kt.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <embree3/rtcore.h>

#include "core/scene.h"

namespace lmm {

struct ErrorSink;

class EmbreeScene {
 public:
  // threads = 0: Embree's default (all cores).
  EmbreeScene(const Scene& scene, int threads);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCScene all() const { return all_; }                 // every object
  RTCScene transparent() const { return transparent_; } // kt > 0 objects; null if none
  // Maps a geomID of transparent() to the object index.
  unsigned transparent_object(unsigned geom) const { return transparent_ids_[geom]; }

 private:
  std::unique_ptr<ErrorSink> errors_;
  RTCDevice device_ = nullptr;
  RTCScene all_ = nullptr, transparent_ = nullptr;
  std::vector<unsigned> transparent_ids_;
};

}  // namespace lmm
