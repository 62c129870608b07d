// The Vulkan calls the module uses, loaded at run time from libvulkan.so.1
// (dlopen), so the module itself loads on a machine without a Vulkan loader
// and its probe can say so, instead of the host failing to dlopen it.
#pragma once
#define VK_NO_PROTOTYPES
#include <vulkan/vulkan.h>

#include <string>

namespace lmm::vk {

#define LMM_VK_GLOBAL_FNS(X)                 \
  X(vkCreateInstance)                        \
  X(vkEnumerateInstanceLayerProperties)      \
  X(vkEnumerateInstanceExtensionProperties)

#define LMM_VK_INSTANCE_FNS(X)                  \
  X(vkDestroyInstance)                          \
  X(vkEnumeratePhysicalDevices)                 \
  X(vkGetPhysicalDeviceProperties)              \
  X(vkGetPhysicalDeviceFeatures)                \
  X(vkGetPhysicalDeviceQueueFamilyProperties)   \
  X(vkGetPhysicalDeviceFormatProperties)        \
  X(vkGetPhysicalDeviceMemoryProperties)        \
  X(vkCreateDevice)                             \
  X(vkGetDeviceProcAddr)

#define LMM_VK_DEVICE_FNS(X)       \
  X(vkDestroyDevice)               \
  X(vkGetDeviceQueue)              \
  X(vkDeviceWaitIdle)              \
  X(vkCreateCommandPool)           \
  X(vkDestroyCommandPool)          \
  X(vkAllocateCommandBuffers)      \
  X(vkResetCommandBuffer)          \
  X(vkBeginCommandBuffer)          \
  X(vkEndCommandBuffer)            \
  X(vkQueueSubmit)                 \
  X(vkCreateFence)                 \
  X(vkDestroyFence)                \
  X(vkWaitForFences)               \
  X(vkResetFences)                 \
  X(vkCreateBuffer)                \
  X(vkDestroyBuffer)               \
  X(vkGetBufferMemoryRequirements) \
  X(vkAllocateMemory)              \
  X(vkFreeMemory)                  \
  X(vkBindBufferMemory)            \
  X(vkMapMemory)                   \
  X(vkUnmapMemory)                 \
  X(vkCreateImage)                 \
  X(vkDestroyImage)                \
  X(vkGetImageMemoryRequirements)  \
  X(vkBindImageMemory)             \
  X(vkCreateImageView)             \
  X(vkDestroyImageView)            \
  X(vkCreateRenderPass)            \
  X(vkDestroyRenderPass)           \
  X(vkCreateFramebuffer)           \
  X(vkDestroyFramebuffer)          \
  X(vkCreateShaderModule)          \
  X(vkDestroyShaderModule)         \
  X(vkCreatePipelineLayout)        \
  X(vkDestroyPipelineLayout)       \
  X(vkCreateGraphicsPipelines)     \
  X(vkDestroyPipeline)             \
  X(vkCreateQueryPool)             \
  X(vkDestroyQueryPool)            \
  X(vkGetQueryPoolResults)         \
  X(vkCmdResetQueryPool)           \
  X(vkCmdWriteTimestamp)           \
  X(vkCmdBeginRenderPass)          \
  X(vkCmdEndRenderPass)            \
  X(vkCmdBindPipeline)             \
  X(vkCmdBindVertexBuffers)        \
  X(vkCmdPushConstants)            \
  X(vkCmdSetScissor)               \
  X(vkCmdSetViewport)              \
  X(vkCmdDraw)                     \
  X(vkCmdDrawIndexed)              \
  X(vkCmdBindIndexBuffer)          \
  X(vkCmdCopyImageToBuffer)        \
  X(vkCmdPipelineBarrier)

#define LMM_VK_DECLARE(name) extern PFN_##name name;
LMM_VK_GLOBAL_FNS(LMM_VK_DECLARE)
LMM_VK_INSTANCE_FNS(LMM_VK_DECLARE)
LMM_VK_DEVICE_FNS(LMM_VK_DECLARE)
extern PFN_vkGetInstanceProcAddr vkGetInstanceProcAddr;
#undef LMM_VK_DECLARE

// Opens the loader once (thread-safe). False with `why` when there is none.
// Every core call is taken from the loader's own exports, which dispatch on
// the handle: safe with several instances/devices (with or without layers)
// alive at once. Extension calls come from vkGetInstanceProcAddr per instance.
bool load_loader(std::string* why);

const char* result_name(VkResult r);

}  // namespace lmm::vk
