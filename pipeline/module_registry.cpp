// Module discovery and loading (see module_registry.h).
#include "pipeline/module_registry.h"

#include <dlfcn.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "core/error.h"

namespace lmm {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep))
    if (!item.empty()) out.push_back(item);
  return out;
}

// A module file's stem with '_' read as '-': lmm_module_gl_shadowmap.so and
// the name gl-shadowmap meet as lmm-module-gl-shadowmap.
std::string module_stem(const fs::path& file) {
  std::string s = file.stem().string();
  std::replace(s.begin(), s.end(), '_', '-');
  return s;
}

// A string a module declared: NULL reads as "", and it must be one line.
std::string declared(const std::string& file, const char* s, const std::string& what) {
  const std::string v = s ? s : "";
  if (v.find('\n') != std::string::npos || v.size() > 1000)
    throw std::runtime_error(
        fmt::format("{}: the module's {} is not one line of at most 1000 "
                    "characters; fix the module's table",
                    file, what));
  return v;
}

// ABI 1.4's alias and options, checked: the host builds option strings and
// selects by them.
void read_declarations(const std::string& f, const lmm_module_v1& t, ModuleInfo& m) {
  m.declares_options = true;
  m.alias = declared(f, t.alias, "alias");
  if (m.alias.find_first_of("/=, ") != std::string::npos)
    throw std::runtime_error(fmt::format(
        "{}: the module's alias \"{}\" has a '/', '=', ',' or space; fix the module's table", f,
        m.alias));
  constexpr uint32_t kMaxOptions = 256;
  if (t.option_count > kMaxOptions || (t.option_count && !t.options))
    throw std::runtime_error(
        fmt::format("{}: the module declares {} options {}; fix the "
                    "module's table (at most {}, and a non-NULL array)",
                    f, t.option_count, t.options ? "" : "with no array", kMaxOptions));
  for (uint32_t i = 0; i < t.option_count; ++i) {
    const lmm_option_desc& d = t.options[i];
    const std::string what = fmt::format("options[{}]", i);
    ModuleOption o{declared(f, d.name, what + ".name"), declared(f, d.type, what + ".type"),
                   declared(f, d.default_value, what + ".default_value"),
                   declared(f, d.help, what + ".help"), d.host_setting};
    if (o.name.empty() || o.name.find_first_of("=, ") != std::string::npos)
      throw std::runtime_error(fmt::format(
          "{}: the module's {}.name \"{}\" is empty or has a '=', ',' or space; fix the "
          "module's table",
          f, what, o.name));
    if (o.host_setting > LMM_HOST_SETTING_THREADS)
      throw std::runtime_error(fmt::format(
          "{}: the module's option {} asks for host setting {}, which this lmm does not know "
          "(it knows {} = threads); rebuild the module against this lmm's lmm_module.h",
          f, o.name, o.host_setting, int(LMM_HOST_SETTING_THREADS)));
    m.options.push_back(std::move(o));
  }
}

// Whether the "key=value,key=value" string `options` names `key`.
bool names_key(const std::string& options, const std::string& key) {
  for (const std::string& kv : split(options, ','))
    if (kv.substr(0, kv.find('=')) == key) return true;
  return false;
}

}  // namespace

std::string options_with_host_settings(const ModuleInfo& m, const std::string& user, int threads) {
  std::string out = user;
  for (const ModuleOption& o : m.options) {
    if (o.host_setting != LMM_HOST_SETTING_THREADS || names_key(user, o.name)) continue;
    if (!out.empty()) out += ',';
    out += fmt::format("{}={}", o.name, threads);
  }
  return out;
}

std::vector<std::string> disabled_modules_from_env() {
  const char* env = std::getenv("LMM_DISABLE_MODULES");
  return env ? split(env, ',') : std::vector<std::string>{};
}

std::vector<std::string> capability_list(uint32_t caps) {
  std::vector<std::string> names;
  if (caps & LMM_CAP_TRANSPARENT_OCCLUDERS) names.push_back("transparent-occluders");
  if (caps & LMM_CAP_THREAD_SAFE_QUERY) names.push_back("thread-safe");
  if (caps & LMM_CAP_CAMERA_DEPTH) names.push_back("camera-depth");
  if (caps & LMM_CAP_BLOCKER_DISTANCE) names.push_back("blocker-distance");
  if (caps & LMM_CAP_NODE_INDICES) names.push_back("node-indices");
  return names;
}

std::string capability_names(uint32_t caps) {
  const std::vector<std::string> names = capability_list(caps);
  return names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", "));
}

ModuleInfo open_module(const fs::path& file, bool probe) {
  const std::string f = file.string();
  // Never closed: a module's code may be referenced by objects it created.
  void* handle = ::dlopen(f.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw std::runtime_error(fmt::format("{}: cannot load: {}", f, ::dlerror()));
  auto entry = reinterpret_cast<lmm_module_entry_v1_fn>(::dlsym(handle, LMM_MODULE_ENTRY_SYMBOL));
  if (!entry)
    throw std::runtime_error(fmt::format(
        "{}: not an lmm module for this version: it has no symbol {} (built for another ABI "
        "version, or not a module); rebuild it against this lmm's backends/lmm_module.h",
        f, LMM_MODULE_ENTRY_SYMBOL));
  const lmm_module_v1* t = entry();
  if (!t)
    throw std::runtime_error(fmt::format("{}: {} returned no table", f, LMM_MODULE_ENTRY_SYMBOL));
  if (t->abi_version != LMM_MODULE_ABI_VERSION)
    throw std::runtime_error(
        fmt::format("{}: module ABI version {} but this lmm speaks version {}; "
                    "rebuild the module against this lmm's lmm_module.h",
                    f, t->abi_version, LMM_MODULE_ABI_VERSION));
  // Minor versions append members: a 1.0/1.1 table (no camera_depth) still loads.
  if (t->struct_size < LMM_MODULE_SIZE_V1_0)
    throw std::runtime_error(
        fmt::format("{}: module table is {} bytes, expected at least {}; "
                    "rebuild the module against this lmm's lmm_module.h",
                    f, t->struct_size, LMM_MODULE_SIZE_V1_0));
  if (!t->name || !*t->name || !t->probe || !t->create || !t->destroy || !t->set_scene ||
      !t->query || !t->last_error || !t->stats_json)
    throw std::runtime_error(fmt::format("{}: module table has a missing name or function", f));

  ModuleInfo m;
  m.file = file, m.table = t, m.name = t->name;
  m.version = t->version ? t->version : "?";
  m.description = t->description ? t->description : "";
  m.capabilities = t->capabilities;
  // Camera depth needs the 1.2 member as well as the flag.
  if (t->struct_size < LMM_MODULE_SIZE_V1_2 || !t->camera_depth)
    m.capabilities &= ~uint32_t(LMM_CAP_CAMERA_DEPTH);
  if (t->struct_size < LMM_MODULE_SIZE_V1_3 || !t->query_blockers)
    m.capabilities &= ~uint32_t(LMM_CAP_BLOCKER_DISTANCE);
  if (t->struct_size < LMM_MODULE_SIZE_V1_4 || !t->query_nodes)
    m.capabilities &= ~uint32_t(LMM_CAP_NODE_INDICES);
  m.abi_minor = t->struct_size >= LMM_MODULE_SIZE_V1_4   ? 4
                : t->struct_size >= LMM_MODULE_SIZE_V1_3 ? 3
                : t->struct_size >= LMM_MODULE_SIZE_V1_2 ? 2
                                                         : 0;  // 1.0 and 1.1 tables are alike
  if (m.abi_minor >= 4) read_declarations(f, *t, m);
  if (probe) probe_module(m);
  return m;
}

void probe_module(ModuleInfo& m) {
  if (m.probed) return;
  m.probed = true;
  if (m.disabled) {
    m.usable = false;
    m.probe_message = "disabled by LMM_DISABLE_MODULES";
    return;
  }
  char reason[512] = {0};
  m.usable = m.table->probe(reason, sizeof reason) != 0;
  reason[sizeof reason - 1] = 0;
  m.probe_message = reason;
  if (!m.usable && m.probe_message.empty())
    m.probe_message = "the module's probe failed without a reason";
}

const std::vector<ModuleInfo>& ModuleRegistry::modules() const {
  for (ModuleInfo& m : modules_) probe_module(m);
  return modules_;
}

std::vector<std::string> ModuleRegistry::names() const {
  std::vector<std::string> out;
  for (const ModuleInfo& m : modules_) out.push_back(m.name);
  return out;
}

std::vector<fs::path> ModuleRegistry::default_search_path() {
  std::vector<fs::path> out;
  if (const char* env = std::getenv("LMM_MODULE_PATH"))
    for (const std::string& p : split(env, ':')) out.emplace_back(p);
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back(exe.parent_path().parent_path() / "lib" / "lmm" / "modules");
  return out;
}

bool ModuleRegistry::is_disabled(const std::string& name) const {
  return std::find(disabled_.begin(), disabled_.end(), name) != disabled_.end();
}

ModuleRegistry::ModuleRegistry(const std::vector<fs::path>& search,
                               std::vector<std::string> disabled)
    : disabled_(std::move(disabled)) {
  std::vector<fs::path> files;
  for (const fs::path& p : search) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> in_dir;
      for (const auto& e : fs::directory_iterator(p, ec))
        if (e.path().extension() == ".so") in_dir.push_back(e.path());
      std::sort(in_dir.begin(), in_dir.end());  // a stable listing order
      files.insert(files.end(), in_dir.begin(), in_dir.end());
    } else if (fs::exists(p, ec)) {
      files.push_back(p);
    } else {
      failures_.push_back({p, "no such file or folder (an entry of the module search path)", true});
    }
  }
  for (const fs::path& f : files) {
    try {
      ModuleInfo m = open_module(f, /*probe=*/false);
      m.disabled = is_disabled(m.name);
      auto same = std::find_if(modules_.begin(), modules_.end(),
                               [&](const ModuleInfo& o) { return o.name == m.name; });
      if (same != modules_.end()) {
        std::error_code eq;
        if (fs::equivalent(same->file, f, eq)) continue;
        failures_.push_back(
            {f, fmt::format("module \"{}\" is already provided by {} (searched earlier)", m.name,
                            same->file.string())});
        continue;
      }
      modules_.push_back(std::move(m));
    } catch (const std::exception& e) {
      failures_.push_back({f, e.what()});
    }
  }
  for (const std::string& name : disabled_) {
    const bool found =
        std::any_of(modules_.begin(), modules_.end(),
                    [&](const ModuleInfo& m) { return m.name == name; }) ||
        std::any_of(failures_.begin(), failures_.end(), [&](const ModuleLoadFailure& f) {
          return !f.missing && module_stem(f.file) == module_stem("lmm_module_" + name);
        });
    if (!found && std::find(unknown_disabled_.begin(), unknown_disabled_.end(), name) ==
                      unknown_disabled_.end())
      unknown_disabled_.push_back(name);
  }
}

std::string unknown_disabled_warning(const ModuleRegistry& registry) {
  const std::vector<std::string>& unknown = registry.unknown_disabled();
  if (unknown.empty()) return {};
  const std::vector<std::string> names = registry.names();
  return fmt::format(
      "LMM_DISABLE_MODULES names {}, which no module found is called: {} nothing off (the "
      "modules found: {}; `lmm modules` lists them)",
      fmt::join(unknown, ", "), unknown.size() == 1 ? "it switches" : "they switch",
      names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", ")));
}

ModuleInfo ModuleRegistry::select(const std::string& name_or_path, const std::string& what) const {
  // Only the error paths probe every module (to list the usable ones).
  auto listing_of_usable = [&] {
    std::vector<std::string> usable;
    for (const ModuleInfo& m : modules())
      if (m.usable) usable.push_back(m.name);
    return usable.empty() ? std::string("no module is usable here (see `lmm modules`)")
                          : fmt::format("usable modules: {}", fmt::join(usable, ", "));
  };

  // An empty name would match a module without an alias.
  if (name_or_path.empty())
    throw InputError(
        fmt::format("{}: no module named (the name is empty); {}", what, listing_of_usable()));
  if (name_or_path.find('/') != std::string::npos) {
    ModuleInfo m;
    try {
      m = open_module(name_or_path, /*probe=*/false);
    } catch (const std::exception& e) {
      throw InputError(fmt::format("{} {}: {}", what, name_or_path, e.what()));
    }
    m.disabled = is_disabled(m.name);
    probe_module(m);
    if (!m.usable)
      throw InputError(fmt::format("{} {}: module \"{}\" is unusable here: {}; {}", what,
                                   name_or_path, m.name, m.probe_message, listing_of_usable()));
    return m;
  }
  // A name first: an alias never hides another module's name.
  auto named = std::find_if(modules_.begin(), modules_.end(),
                            [&](const ModuleInfo& m) { return m.name == name_or_path; });
  if (named == modules_.end())
    named = std::find_if(modules_.begin(), modules_.end(), [&](const ModuleInfo& m) {
      return !m.alias.empty() && m.alias == name_or_path;
    });
  if (named != modules_.end()) {
    ModuleInfo& m = *named;
    probe_module(m);
    if (!m.usable)
      throw InputError(fmt::format("{} {}: the module is unusable here: {}; {}", what, name_or_path,
                                   m.probe_message, listing_of_usable()));
    return m;
  }
  // A file named like the module that did not load: its reason, not "no such".
  const std::string want = module_stem("lmm_module_" + name_or_path);
  std::string missing;  // search path entries that do not exist: a likely cause
  for (const ModuleLoadFailure& f : failures_) {
    if (f.missing) {
      missing += fmt::format("; the search path entry {} does not exist", f.file.string());
      continue;
    }
    if (module_stem(f.file) == want)
      throw InputError(fmt::format("{} {}: {} was found but did not load: {}; {}", what,
                                   name_or_path, f.file.string(), f.reason, listing_of_usable()));
  }
  throw InputError(
      fmt::format("{} {}: no such module; {}{}", what, name_or_path, listing_of_usable(), missing));
}

}  // namespace lmm
