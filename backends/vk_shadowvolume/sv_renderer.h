// The Vulkan side of the stencil pass: one depth-stencil atlas page, two
// pipelines (front face by the view sign), per-light volume vertex buffers,
// and a pass per page that clears depth to the layer plane and stencil to
// c(v), draws the volume once per tile (scissored), and copies the stencil
// aspect to a host buffer. The 8-bit stencil wraps: it ends as the winding
// number mod 256 (a multiple of 256 crossings reads as 0, "lit").
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "backends/vk_shadowvolume/layer_plan.h"
#include "backends/vk_shadowvolume/sv_geometry.h"
#include "backends/vk_shadowvolume/vk_device.h"

namespace lmm::sv {

struct RenderStats {
  uint64_t passes = 0, tiles = 0, draws_triangles = 0;
  double gpu_ms = 0, copy_ms = 0, submit_wait_ms = 0;
};

class Renderer {
 public:
  static std::unique_ptr<Renderer> create(std::unique_ptr<vk::Device> dev, std::string* why);
  ~Renderer();
  vk::Device& device() { return *dev_; }
  int max_dim() const { return max_dim_; }

  // Vertices (x, y, z, w) and a triangle list over them for slot `slot`,
  // replacing any. `triangles` may list a subset of `indices` in any order:
  // triangle t of the upload is indices[3 * order[t] ..].
  bool upload(uint32_t slot, const std::vector<float>& xyzw, const std::vector<uint32_t>& indices,
              const std::vector<uint32_t>& order, std::string* why);
  void clear_slots();
  // Renders every page of `plan` with the volume in `slot`; `page_done`
  // gets each page's stencil bytes (row-major, the given row stride).
  bool render(uint32_t slot, const Plan& plan, const ViewDir& view,
              const std::function<void(int, const uint8_t*, int)>& page_done, std::string* why);
  const RenderStats& stats() const { return stats_; }

 private:
  struct Buffer {
    VkBuffer buf = VK_NULL_HANDLE;
    VkDeviceMemory mem = VK_NULL_HANDLE;
    void* map = nullptr;
    VkDeviceSize size = 0;
    uint32_t vertices = 0;
  };
  struct Volume {
    Buffer vertices, indices;
    uint32_t triangles = 0;
  };
  Renderer() = default;
  bool init(std::string* why);
  bool make_buffer(VkDeviceSize size, VkBufferUsageFlags usage, Buffer* b, std::string* why);
  void free_buffer(Buffer& b);
  bool ensure_target(int w, int h, std::string* why);
  void free_target();

  std::unique_ptr<vk::Device> dev_;
  int max_dim_ = 4096;
  VkRenderPass pass_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipe_[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};  // [0] view sign +1, [1] -1
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  // The atlas page and its readback buffer.
  int tw_ = 0, th_ = 0;
  VkImage image_ = VK_NULL_HANDLE;
  VkDeviceMemory image_mem_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  VkFramebuffer fb_ = VK_NULL_HANDLE;
  Buffer readback_;
  std::map<uint32_t, Volume> volumes_;
  RenderStats stats_;
};

}  // namespace lmm::sv
