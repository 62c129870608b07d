// A whole scene from one model file (`lmm render MODEL.glb`): the model's
// triangles and materials, its camera and lights where it has them, and the
// documented defaults (docs/scenes-gltf.md) where it has not. The scene is
// built as a whitted-scene-1 document first and then read by the ordinary
// scene loader, so `--print-scene` writes exactly the scene that is rendered.
#pragma once
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "core/mesh_assimp.h"
#include "core/scene.h"

namespace lmm {

// Whether `lmm render` reads this file as a model rather than as a scene:
// a model extension (core/mesh_assimp.h) or .obj, .off, .ply.
bool is_model_file(const std::filesystem::path& file);

// The whitted-scene-1 document of a model: `mesh_ref` is how its objects name
// the model file (relative to where the document will live). `notes` gets
// what the mapping changed (spot lights as points, a directional light as a
// far point light, a default camera or light).
nlohmann::ordered_json model_scene_json(const Model& model, const std::string& mesh_ref,
                                        std::vector<std::string>& notes);

// Reads `file` as a model and returns the scene `lmm render` renders, with
// the reader's and the mapping's notes in Scene::warnings. When `document` is
// given it receives the equivalent whitted-scene-1 document, naming the model
// relative to `document_dir`. `edit`, when given, changes the document before
// it is read (the command line's settings, for --print-scene), so that the
// scene returned and the document written stay one.
Scene load_model_scene(const std::filesystem::path& file,
                       nlohmann::ordered_json* document = nullptr,
                       const std::filesystem::path& document_dir = {},
                       const std::function<void(nlohmann::ordered_json&)>& edit = {});

}  // namespace lmm
