// Headless Vulkan: an instance without any surface extension, the physical
// device chosen (discrete > integrated > virtual > CPU, e.g. lavapipe), one
// graphics queue, and a depth-stencil format the device can render and copy.
// Optional: the Khronos validation layer with a VK_EXT_debug_utils messenger
// that counts every warning/error it reports.
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "backends/vk_shadowvolume/vk_loader.h"

namespace lmm::vk {

struct DeviceOptions {
  bool validation = false;    // enable VK_LAYER_KHRONOS_validation (must be installed)
  std::string device_filter;  // substring of the device name to prefer; "" = by type
  std::string format = "auto";  // auto | d32s8 | d24s8
  bool probe_only = false;      // stop after choosing the device (no VkDevice)
};

class Device {
 public:
  // Null with `why` (words a user can act on) when Vulkan cannot run here.
  static std::unique_ptr<Device> create(const DeviceOptions& opt, std::string* why);
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  VkInstance instance = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queue_family = 0;
  VkFormat depth_format = VK_FORMAT_UNDEFINED;
  VkPhysicalDeviceProperties props{};
  VkPhysicalDeviceMemoryProperties memory{};
  bool timestamps = false;  // the queue writes timestamps
  bool validation = false;  // the layer is on
  std::string name;         // device name and type, for stats and the probe

  // A memory type index allowed by `bits` with all of `want`; UINT32_MAX if none.
  uint32_t memory_type(uint32_t bits, VkMemoryPropertyFlags want) const;

  uint64_t validation_messages() const { return messages_.load(); }
  std::string first_messages() const;
  void on_message(const char* text);  // the messenger callback's sink

 private:
  Device() = default;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  PFN_vkCreateDebugUtilsMessengerEXT create_messenger_ = nullptr;
  PFN_vkDestroyDebugUtilsMessengerEXT destroy_messenger_ = nullptr;
  std::atomic<uint64_t> messages_{0};
  mutable std::mutex mutex_;
  std::vector<std::string> first_;
};

// The probe: can a Device be created here? `text` gets the device found, or
// why not.
bool probe(std::string* text);

const char* format_name(VkFormat f);

}  // namespace lmm::vk
