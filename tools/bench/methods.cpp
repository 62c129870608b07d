// Which methods a bench runs (see plan_methods in bench.h): the registry's
// modules, each usable one picked up by name, so modules written later (GL,
// Vulkan) join the matrix as soon as they are installed.
#include <fmt/format.h>

#include <algorithm>
#include <set>

#include "core/error.h"
#include "pipeline/area_light.h"
#include "tools/bench/bench.h"

namespace lmm::bench {

namespace {

// The brute-force module costs O(nodes x triangles) per light: hours on garden.
constexpr const char* kSlowModule = "reference";

const ModuleInfo* find(const ModuleRegistry& reg, const std::string& name) {
  for (const ModuleInfo& m : reg.modules())
    if (m.name == name) return &m;
  return nullptr;
}

std::string why_unusable(const ModuleInfo& m) {
  if (m.disabled) return "disabled by LMM_DISABLE_MODULES";
  return fmt::format("its probe failed: {}",
                     m.probe_message.empty() ? "(no message)" : m.probe_message);
}

Method lmm_method(const ModuleInfo& m, bool light = false) {
  return {"lmm+" + m.name + (light ? ":light" : ""), m.name, m, 0, light};
}

}  // namespace

int parse_area_method(const std::string& spec, const std::string& what) {
  const std::string digits = spec.rfind("area:", 0) == 0 ? spec.substr(5) : "";
  const bool ok =
      !digits.empty() && digits.size() <= 6 &&
      std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
  const int n = ok ? std::stoi(digits) : 0;
  if (n < 1 || n > kMaxLightSamples)
    throw InputError(
        fmt::format("{} {}: expected area:N with N light samples, 1 to {} (e.g. area:64)", what,
                    spec, kMaxLightSamples));
  return n;
}

MethodPlan plan_methods(const Options& o, const ModuleRegistry& reg) {
  MethodPlan plan;
  const ModuleInfo* embree = find(reg, "embree");
  if (!embree || !embree->usable)
    throw InputError(
        fmt::format("lmm bench needs the embree module as its reference: {}; see `lmm modules`",
                    embree ? why_unusable(*embree) : "it was not found on the module search path"));

  std::vector<std::string> wanted;
  if (!o.methods.empty()) {
    for (std::string m : o.methods) {
      if (m != "rt" && m.rfind("lmm+", 0) != 0 && m.rfind("area", 0) != 0)
        m = "lmm+" + m;  // a bare module name
      if (std::find(wanted.begin(), wanted.end(), m) == wanted.end()) wanted.push_back(m);
    }
  } else {
    wanted = {"rt", "lmm+embree", "area:4", "area:16", "area:64", "lmm+embree:light"};
    std::set<std::string> seen{"embree"};
    for (const ModuleInfo& m : reg.modules()) {
      if (!seen.insert(m.name).second) continue;  // a second file of the same name: the first wins
      if (m.name == kSlowModule) {
        plan.notes.push_back(fmt::format(
            "skipped module {}: brute force, O(nodes x triangles) per light, too slow for this "
            "matrix (ask for it with --methods lmm+{})",
            m.name, m.name));
        continue;
      }
      if (!m.usable) {
        plan.notes.push_back(fmt::format("skipped module {}: {}", m.name, why_unusable(m)));
        continue;
      }
      wanted.push_back("lmm+" + m.name);
    }
  }
  for (const ModuleLoadFailure& f : reg.failures())
    plan.notes.push_back(fmt::format("skipped {}: not loaded: {}", f.file.string(), f.reason));
  if (const std::string w = unknown_disabled_warning(reg); !w.empty())
    plan.notes.push_back("warning: " + w);

  // rt and lmm+embree first: every other run is measured against them.
  plan.methods.push_back({"rt", "", {}});
  plan.methods.push_back(lmm_method(*embree));
  bool rt = false, lmm_embree = false;
  for (const std::string& w : wanted) {
    if (w == "rt") {
      rt = true;
      continue;
    }
    if (w.rfind("area", 0) == 0) {
      const int n = parse_area_method(w, "--methods");
      plan.methods.push_back({fmt::format("area:{}", n), "", {}, n});
      continue;
    }
    // "lmm+MODULE:light": the module with --penumbra light.
    const bool light = w.size() > 10 && w.compare(w.size() - 6, 6, ":light") == 0;
    const std::string name = w.substr(4, w.size() - 4 - (light ? 6 : 0));
    if (name == "embree" && !light) {
      lmm_embree = true;
      continue;
    }
    const ModuleInfo* m = find(reg, name);
    if (!m)
      throw InputError(
          fmt::format("--methods {}: no module named \"{}\" (see `lmm modules`)", w, name));
    if (!m->usable)
      throw InputError(
          fmt::format("--methods {}: module {} is unusable here: {}", w, name, why_unusable(*m)));
    plan.methods.push_back(lmm_method(*m, light));
  }
  if (!rt || !lmm_embree)
    plan.notes.push_back(
        "rt and lmm+embree are run anyway: every other method is measured against them");
  return plan;
}

}  // namespace lmm::bench
