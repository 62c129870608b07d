#include "backends/vk_shadowvolume/vk_device.h"

#include <cstdio>
#include <cstring>

namespace lmm::vk {

namespace {

const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";
const char* kSuggest = "; use --visibility embree instead";

int type_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
  }
}

const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

VKAPI_ATTR VkBool32 VKAPI_CALL on_debug(VkDebugUtilsMessageSeverityFlagBitsEXT,
                                        VkDebugUtilsMessageTypeFlagsEXT,
                                        const VkDebugUtilsMessengerCallbackDataEXT* data,
                                        void* user) {
  static_cast<Device*>(user)->on_message(data && data->pMessage ? data->pMessage : "(none)");
  return VK_FALSE;
}

bool has_layer(const char* name) {
  uint32_t n = 0;
  if (vkEnumerateInstanceLayerProperties(&n, nullptr) != VK_SUCCESS) return false;
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  for (const auto& l : layers)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

bool has_instance_extension(const char* name, const char* layer) {
  uint32_t n = 0;
  if (vkEnumerateInstanceExtensionProperties(layer, &n, nullptr) != VK_SUCCESS) return false;
  std::vector<VkExtensionProperties> ext(n);
  vkEnumerateInstanceExtensionProperties(layer, &n, ext.data());
  for (const auto& e : ext)
    if (std::strcmp(e.extensionName, name) == 0) return true;
  return false;
}

// Renders as a depth-stencil attachment and copies its stencil aspect out.
bool format_ok(VkPhysicalDevice pd, VkFormat f) {
  VkFormatProperties fp{};
  vkGetPhysicalDeviceFormatProperties(pd, f, &fp);
  const VkFormatFeatureFlags need =
      VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_FORMAT_FEATURE_TRANSFER_SRC_BIT;
  return (fp.optimalTilingFeatures & need) == need;
}

struct Choice {
  VkPhysicalDevice pd = VK_NULL_HANDLE;
  uint32_t family = 0;
  VkFormat format = VK_FORMAT_UNDEFINED;
  VkPhysicalDeviceProperties props{};
};

// The best usable device, or why none is.
bool choose(VkInstance inst, const DeviceOptions& opt, Choice* out, std::string* why) {
  uint32_t n = 0;
  VkResult r = vkEnumeratePhysicalDevices(inst, &n, nullptr);
  if (r != VK_SUCCESS || n == 0) {
    *why = "Vulkan found no device (no driver installed, or VK_ICD_FILENAMES / "
           "VK_DRIVER_FILES points at none); install mesa-vulkan-drivers for lavapipe";
    return false;
  }
  std::vector<VkPhysicalDevice> pds(n);
  vkEnumeratePhysicalDevices(inst, &n, pds.data());
  std::string rejected;
  bool found = false;
  int best_rank = 1 << 30;
  for (VkPhysicalDevice pd : pds) {
    VkPhysicalDeviceProperties p{};
    vkGetPhysicalDeviceProperties(pd, &p);
    std::string problem;
    VkPhysicalDeviceFeatures f{};
    vkGetPhysicalDeviceFeatures(pd, &f);
    uint32_t nq = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, nullptr);
    std::vector<VkQueueFamilyProperties> q(nq);
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, q.data());
    uint32_t family = UINT32_MAX;
    for (uint32_t i = 0; i < nq; ++i)
      if (q[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) {
        family = i;
        break;
      }
    VkFormat fmt = VK_FORMAT_UNDEFINED;
    if (opt.format != "d24s8" && format_ok(pd, VK_FORMAT_D32_SFLOAT_S8_UINT))
      fmt = VK_FORMAT_D32_SFLOAT_S8_UINT;
    else if (opt.format != "d32s8" && format_ok(pd, VK_FORMAT_D24_UNORM_S8_UINT))
      fmt = VK_FORMAT_D24_UNORM_S8_UINT;
    if (family == UINT32_MAX)
      problem = "no graphics queue";
    else if (!f.depthClamp)
      problem = "no depthClamp feature (needed for the volume sides at infinity)";
    else if (fmt == VK_FORMAT_UNDEFINED)
      problem = opt.format == "auto"
                    ? "neither D32_SFLOAT_S8_UINT nor D24_UNORM_S8_UINT as a copyable "
                      "depth-stencil attachment"
                    : "format " + opt.format + " is not a copyable depth-stencil attachment";
    else if (!opt.device_filter.empty() && !std::strstr(p.deviceName, opt.device_filter.c_str()))
      problem = "name does not contain \"" + opt.device_filter + "\" (option device=)";
    if (!problem.empty()) {
      rejected += std::string(rejected.empty() ? "" : "; ") + p.deviceName + ": " + problem;
      continue;
    }
    const int rank = type_rank(p.deviceType);
    if (!found || rank < best_rank) {
      *out = {pd, family, fmt, p};
      best_rank = rank;
      found = true;
    }
  }
  if (!found) *why = "no usable Vulkan device: " + rejected;
  return found;
}

VkInstance make_instance(bool validation, bool debug_utils, std::string* why) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "lmm vk-shadowvolume";
  app.apiVersion = VK_API_VERSION_1_1;
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  const char* layers[] = {kValidationLayer};
  const char* exts[] = {VK_EXT_DEBUG_UTILS_EXTENSION_NAME};
  if (validation) ci.enabledLayerCount = 1, ci.ppEnabledLayerNames = layers;
  if (debug_utils) ci.enabledExtensionCount = 1, ci.ppEnabledExtensionNames = exts;
  VkInstance inst = VK_NULL_HANDLE;
  VkResult r = vkCreateInstance(&ci, nullptr, &inst);
  if (r != VK_SUCCESS) {
    *why = std::string("vkCreateInstance failed (") + result_name(r) + ")";
    if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
      *why += ": no Vulkan driver found (install mesa-vulkan-drivers for lavapipe, or check "
              "VK_ICD_FILENAMES / VK_DRIVER_FILES)";
    return VK_NULL_HANDLE;
  }
  return inst;
}

}  // namespace

const char* format_name(VkFormat f) {
  switch (f) {
    case VK_FORMAT_D32_SFLOAT_S8_UINT: return "D32_SFLOAT_S8_UINT";
    case VK_FORMAT_D24_UNORM_S8_UINT: return "D24_UNORM_S8_UINT";
    default: return "?";
  }
}

uint32_t Device::memory_type(uint32_t bits, VkMemoryPropertyFlags want) const {
  for (uint32_t i = 0; i < memory.memoryTypeCount; ++i)
    if ((bits & (1u << i)) && (memory.memoryTypes[i].propertyFlags & want) == want) return i;
  return UINT32_MAX;
}

void Device::on_message(const char* text) {
  messages_.fetch_add(1);
  std::fprintf(stderr, "vk-shadowvolume: validation: %s\n", text);
  std::lock_guard<std::mutex> lock(mutex_);
  if (first_.size() < 4) first_.push_back(text);
}

std::string Device::first_messages() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string s;
  for (const auto& m : first_) s += (s.empty() ? "" : " | ") + m;
  return s;
}

std::unique_ptr<Device> Device::create(const DeviceOptions& opt, std::string* why) {
  if (!load_loader(why)) {
    *why += kSuggest;
    return nullptr;
  }
  std::unique_ptr<Device> d(new Device);
  if (opt.validation && !has_layer(kValidationLayer)) {
    *why = std::string("validation=1 asked for ") + kValidationLayer +
           ", which is not installed (Debian: vulkan-validationlayers)";
    return nullptr;
  }
  const bool utils = opt.validation && has_instance_extension(VK_EXT_DEBUG_UTILS_EXTENSION_NAME,
                                                              nullptr);
  if (opt.validation && !utils) {
    *why = "validation=1 needs VK_EXT_debug_utils to count the messages; the loader lacks it";
    return nullptr;
  }
  d->instance = make_instance(opt.validation, utils, why);
  if (!d->instance) {
    *why += kSuggest;
    return nullptr;
  }
  d->validation = opt.validation;
  if (utils) {
    d->create_messenger_ = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(d->instance, "vkCreateDebugUtilsMessengerEXT"));
    d->destroy_messenger_ = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(d->instance, "vkDestroyDebugUtilsMessengerEXT"));
  }
  if (utils && d->create_messenger_) {
    VkDebugUtilsMessengerCreateInfoEXT mi{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    mi.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                         VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    mi.pfnUserCallback = on_debug;
    mi.pUserData = d.get();
    if (d->create_messenger_(d->instance, &mi, nullptr, &d->messenger_) != VK_SUCCESS) {
      *why = "could not create the VK_EXT_debug_utils messenger for validation=1";
      return nullptr;
    }
  }
  Choice c;
  if (!choose(d->instance, opt, &c, why)) {
    *why += kSuggest;
    return nullptr;
  }
  d->physical = c.pd;
  d->queue_family = c.family;
  d->depth_format = c.format;
  d->props = c.props;
  vkGetPhysicalDeviceMemoryProperties(c.pd, &d->memory);
  uint32_t nq = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(c.pd, &nq, nullptr);
  std::vector<VkQueueFamilyProperties> q(nq);
  vkGetPhysicalDeviceQueueFamilyProperties(c.pd, &nq, q.data());
  d->timestamps = q[c.family].timestampValidBits > 0 && c.props.limits.timestampPeriod > 0.0f;
  d->name = std::string(c.props.deviceName) + " (" + type_name(c.props.deviceType) + ")";
  if (opt.probe_only) return d;

  const float prio = 1.0f;
  VkDeviceQueueCreateInfo qi{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qi.queueFamilyIndex = c.family;
  qi.queueCount = 1;
  qi.pQueuePriorities = &prio;
  VkPhysicalDeviceFeatures feats{};
  feats.depthClamp = VK_TRUE;
  VkDeviceCreateInfo di{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  di.queueCreateInfoCount = 1;
  di.pQueueCreateInfos = &qi;
  di.pEnabledFeatures = &feats;
  VkResult r = vkCreateDevice(c.pd, &di, nullptr, &d->device);
  if (r != VK_SUCCESS) {
    *why = std::string("vkCreateDevice on ") + c.props.deviceName + " failed (" + result_name(r) +
           ")" + kSuggest;
    d->device = VK_NULL_HANDLE;
    return nullptr;
  }
  vkGetDeviceQueue(d->device, c.family, 0, &d->queue);
  return d;
}

Device::~Device() {
  if (device) vkDestroyDevice(device, nullptr);
  if (messenger_ && destroy_messenger_)
    destroy_messenger_(instance, messenger_, nullptr);
  if (instance) vkDestroyInstance(instance, nullptr);
}

bool probe(std::string* text) {
  std::string why;
  DeviceOptions opt;
  opt.probe_only = true;  // cheap: instance, devices, features, formats; no VkDevice
  auto d = Device::create(opt, &why);
  if (!d) {
    *text = why;
    return false;
  }
  *text = "Vulkan " + std::to_string(VK_API_VERSION_MAJOR(d->props.apiVersion)) + "." +
          std::to_string(VK_API_VERSION_MINOR(d->props.apiVersion)) + " on " + d->name + ", " +
          format_name(d->depth_format);
  return true;
}

}  // namespace lmm::vk
