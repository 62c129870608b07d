// Finding and loading visibility modules (backends/lmm_module.h). Modules are
// shared libraries in the folder lib/lmm/modules beside the program's bin/
// folder, and in LMM_MODULE_PATH (colon-separated folders or .so files, searched
// first). LMM_DISABLE_MODULES=name,name switches modules off (the registry's
// default disabled list; a caller can pass its own instead). Each file is
// opened with dlopen(RTLD_NOW | RTLD_LOCAL) and never closed; its ABI version
// and table size are checked before anything else in it is used.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "backends/lmm_module.h"

namespace lmm {

// One key of a module's create() options (ABI 1.4's lmm_option_desc).
struct ModuleOption {
  std::string name, type, default_value, help;
  uint32_t host_setting = LMM_HOST_SETTING_NONE;
};

struct ModuleInfo {
  std::filesystem::path file;
  const lmm_module_v1* table = nullptr;
  std::string name, version, description;
  std::string alias;                  // "" for none (ABI 1.4)
  uint32_t abi_minor = 0;             // the newest minor version its table's size covers
  bool declares_options = false;      // ABI >= 1.4: `options` is the whole list
  std::vector<ModuleOption> options;  // the keys create() takes (ABI 1.4)
  uint32_t capabilities = 0;
  bool usable = false;
  bool disabled = false;      // named in the registry's disabled list
  bool probed = false;        // probe() has run (usable and probe_message are valid)
  std::string probe_message;  // what the probe found, or why the module is unusable
};

struct ModuleLoadFailure {
  std::filesystem::path file;
  std::string reason;
  bool missing = false;  // a search path entry that does not exist
};

// Opens one module file and (unless `probe` is false) probes it. Throws
// std::runtime_error naming the file and what is wrong: not loadable, no entry
// symbol (not a module, or built for another ABI version), wrong ABI version,
// table too small, missing calls.
ModuleInfo open_module(const std::filesystem::path& file, bool probe = true);
// Runs the module's probe once (a GPU probe can cost a context creation);
// a module marked disabled is never probed.
void probe_module(ModuleInfo& m);

// The names in LMM_DISABLE_MODULES (comma-separated; empty when unset).
std::vector<std::string> disabled_modules_from_env();

// The option string create() gets: `user` (the --module-options string) with
// "key=VALUE" appended for each option declaring a host setting whose key
// `user` does not name (LMM_HOST_SETTING_THREADS: `threads`).
std::string options_with_host_settings(const ModuleInfo& m, const std::string& user, int threads);

// Capability names, e.g. {"transparent-occluders", "thread-safe"}.
std::vector<std::string> capability_list(uint32_t caps);
// The same comma-separated ("none" for none).
std::string capability_names(uint32_t caps);

class ModuleRegistry {
 public:
  // Each entry is a folder (every *.so in it) or a module file. Modules named
  // in `disabled` are listed but never probed nor selectable; the default is
  // LMM_DISABLE_MODULES, read once here.
  explicit ModuleRegistry(const std::vector<std::filesystem::path>& search,
                          std::vector<std::string> disabled = disabled_modules_from_env());
  // LMM_MODULE_PATH entries, then <dir of the running program>/../lib/lmm/modules.
  static std::vector<std::filesystem::path> default_search_path();

  // Every module found, each probed (probes run here, once, not at discovery:
  // selecting one module probes only that one).
  const std::vector<ModuleInfo>& modules() const;
  // The names of the modules found, unprobed.
  std::vector<std::string> names() const;
  // Files that did not load, and search path entries that do not exist.
  const std::vector<ModuleLoadFailure>& failures() const { return failures_; }
  // Names in the disabled list that no module found (loaded or not) has: a
  // misspelt LMM_DISABLE_MODULES switches nothing off, and callers say so.
  const std::vector<std::string>& unknown_disabled() const { return unknown_disabled_; }

  // A usable module by name or alias (a name first), or a module file by path
  // (a name with a '/'). Throws InputError naming `what` (e.g.
  // "--visibility") and listing the usable modules when it is missing or
  // unusable, with the loader's reason when a file of that name failed.
  ModuleInfo select(const std::string& name_or_path, const std::string& what) const;

 private:
  bool is_disabled(const std::string& name) const;

  std::vector<std::string> disabled_;
  mutable std::vector<ModuleInfo> modules_;
  std::vector<ModuleLoadFailure> failures_;
  std::vector<std::string> unknown_disabled_;
};

// The warning for a registry's unknown disabled names ("" when none).
std::string unknown_disabled_warning(const ModuleRegistry& registry);

}  // namespace lmm
