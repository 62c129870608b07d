#include "backends/vk_shadowvolume/vk_loader.h"

#include <dlfcn.h>

#include <mutex>

namespace lmm::vk {

#define LMM_VK_DEFINE(name) PFN_##name name = nullptr;
LMM_VK_GLOBAL_FNS(LMM_VK_DEFINE)
LMM_VK_INSTANCE_FNS(LMM_VK_DEFINE)
LMM_VK_DEVICE_FNS(LMM_VK_DEFINE)
#undef LMM_VK_DEFINE
PFN_vkGetInstanceProcAddr vkGetInstanceProcAddr = nullptr;

bool load_loader(std::string* why) {
  static std::once_flag once;
  static std::string error;
  std::call_once(once, [] {
    void* lib = dlopen("libvulkan.so.1", RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
      error = std::string("no Vulkan loader (libvulkan.so.1: ") + dlerror() +
              "); install libvulkan1 and a driver (mesa-vulkan-drivers gives lavapipe)";
      return;
    }
    vkGetInstanceProcAddr =
        reinterpret_cast<PFN_vkGetInstanceProcAddr>(dlsym(lib, "vkGetInstanceProcAddr"));
    if (!vkGetInstanceProcAddr) {
      error = "libvulkan.so.1 has no vkGetInstanceProcAddr (a broken Vulkan loader)";
      return;
    }
#define LMM_VK_LOAD(name) \
  name = reinterpret_cast<PFN_##name>(vkGetInstanceProcAddr(nullptr, #name));
    LMM_VK_GLOBAL_FNS(LMM_VK_LOAD)
#undef LMM_VK_LOAD
#define LMM_VK_SYM(name)                                                   \
  name = reinterpret_cast<PFN_##name>(dlsym(lib, #name));                  \
  if (!name && error.empty()) error = std::string("libvulkan.so.1 lacks ") + #name;
    LMM_VK_INSTANCE_FNS(LMM_VK_SYM)
    LMM_VK_DEVICE_FNS(LMM_VK_SYM)
#undef LMM_VK_SYM
    if (!vkCreateInstance || !vkEnumerateInstanceLayerProperties ||
        !vkEnumerateInstanceExtensionProperties)
      error = "the Vulkan loader lacks the global entry points (a broken loader)";
  });
  if (!error.empty() && why) *why = error;
  return error.empty();
}

const char* result_name(VkResult r) {
  switch (r) {
    case VK_SUCCESS: return "VK_SUCCESS";
    case VK_NOT_READY: return "VK_NOT_READY";
    case VK_TIMEOUT: return "VK_TIMEOUT";
    case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_LAYER_NOT_PRESENT: return "VK_ERROR_LAYER_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_FEATURE_NOT_PRESENT: return "VK_ERROR_FEATURE_NOT_PRESENT";
    case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
    default: return "VkResult error";
  }
}

}  // namespace lmm::vk
