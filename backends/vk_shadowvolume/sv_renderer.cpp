#include "backends/vk_shadowvolume/sv_renderer.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>

#include "volume_vert.h"  // SPIR-V from shaders/volume.vert, made at build time

namespace lmm::sv {

using namespace lmm::vk;

namespace {

bool check(VkResult r, const char* what, std::string* why) {
  if (r == VK_SUCCESS) return true;
  *why = std::string("vk-shadowvolume: ") + what + " failed (" + result_name(r) + ")";
  return false;
}

// clip = M * (g, w), column-major for GLSL. With t = (g_A - k w) / s the
// distance behind the layer plane along v (in layers):
//   framebuffer x = g_B - shear_B t + (px - x0 + 0.5) w      (node -> pixel centre)
//   framebuffer y = g_C - shear_C t + (py - y0 + 0.5) w
//   depth         = 0.5 w + t / 4    (the layer plane at 0.5; depth clamp keeps
//                                     everything beyond +-2 layers, in order)
// A point at infinity (w = 0) gets clip w = 0: on the screen's line at
// infinity, so only the clipper's x/y planes cut the faces that reach it.
void tile_matrix(const Tile& t, const ViewDir& v, int W, int H, float out[16]) {
  const int A = v.axis, B = axis_b(A), C = axis_c(A);
  double m[4][5] = {};  // rows clip x,y,z,w; columns g_x, g_y, g_z, w (index 3)
  double T[4] = {};     // t as a row over (g_x, g_y, g_z, w)
  T[A] = 1.0 / v.sign;
  T[3] = -double(t.layer) / v.sign;
  double fx[4] = {}, fy[4] = {};
  for (int j = 0; j < 4; ++j) fx[j] = -v.shear[0] * T[j], fy[j] = -v.shear[1] * T[j];
  fx[B] += 1.0, fx[3] += t.px - t.x0 + 0.5;
  fy[C] += 1.0, fy[3] += t.py - t.y0 + 0.5;
  for (int j = 0; j < 4; ++j) {
    m[0][j] = 2.0 / W * fx[j];
    m[1][j] = 2.0 / H * fy[j];
    m[2][j] = 0.25 * T[j];
  }
  m[0][3] -= 1.0, m[1][3] -= 1.0, m[2][3] += 0.5, m[3][3] = 1.0;
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row) out[col * 4 + row] = float(m[row][col]);
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::unique_ptr<Renderer> Renderer::create(std::unique_ptr<Device> dev, std::string* why) {
  std::unique_ptr<Renderer> r(new Renderer);
  r->dev_ = std::move(dev);
  if (!r->init(why)) return nullptr;
  return r;
}

bool Renderer::init(std::string* why) {
  VkDevice d = dev_->device;
  const auto& lim = dev_->props.limits;
  max_dim_ = int(std::min<uint32_t>({4096u, lim.maxImageDimension2D, lim.maxFramebufferWidth,
                                     lim.maxFramebufferHeight, lim.maxViewportDimensions[0],
                                     lim.maxViewportDimensions[1]}));

  VkAttachmentDescription att{};
  att.format = dev_->depth_format;
  att.samples = VK_SAMPLE_COUNT_1_BIT;
  att.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  att.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  att.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  att.stencilStoreOp = VK_ATTACHMENT_STORE_OP_STORE;
  att.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  att.finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  VkAttachmentReference ref{0, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
  VkSubpassDescription sub{};
  sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  sub.pDepthStencilAttachment = &ref;
  VkSubpassDependency deps[2] = {};
  // The previous page's stencil copy must finish before this pass clears.
  deps[0].srcSubpass = VK_SUBPASS_EXTERNAL;
  deps[0].dstSubpass = 0;
  deps[0].srcStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
  deps[0].srcAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  deps[0].dstStageMask =
      VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
  deps[0].dstAccessMask = VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                          VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
  // The stencil writes must land before the copy reads them.
  deps[1].srcSubpass = 0;
  deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
  deps[1].srcStageMask =
      VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
  deps[1].srcAccessMask = VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
  deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
  deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  VkRenderPassCreateInfo rp{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
  rp.attachmentCount = 1;
  rp.pAttachments = &att;
  rp.subpassCount = 1;
  rp.pSubpasses = &sub;
  rp.dependencyCount = 2;
  rp.pDependencies = deps;
  if (!check(vkCreateRenderPass(d, &rp, nullptr, &pass_), "vkCreateRenderPass", why)) return false;

  VkPushConstantRange pc{VK_SHADER_STAGE_VERTEX_BIT, 0, 64};
  VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pl.pushConstantRangeCount = 1;
  pl.pPushConstantRanges = &pc;
  if (!check(vkCreatePipelineLayout(d, &pl, nullptr, &layout_), "vkCreatePipelineLayout", why))
    return false;

  VkShaderModuleCreateInfo sm{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  sm.codeSize = sizeof(volume_vert_spv);
  sm.pCode = volume_vert_spv;
  VkShaderModule vert = VK_NULL_HANDLE;
  if (!check(vkCreateShaderModule(d, &sm, nullptr, &vert), "vkCreateShaderModule", why))
    return false;
  VkPipelineShaderStageCreateInfo stage{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  stage.stage = VK_SHADER_STAGE_VERTEX_BIT;
  stage.module = vert;
  stage.pName = "main";
  VkVertexInputBindingDescription bind{0, 16, VK_VERTEX_INPUT_RATE_VERTEX};
  VkVertexInputAttributeDescription attr{0, 0, VK_FORMAT_R32G32B32A32_SFLOAT, 0};
  VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  vi.vertexBindingDescriptionCount = 1;
  vi.pVertexBindingDescriptions = &bind;
  vi.vertexAttributeDescriptionCount = 1;
  vi.pVertexAttributeDescriptions = &attr;
  VkPipelineInputAssemblyStateCreateInfo ia{
      VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  vp.viewportCount = 1;
  vp.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo rs{
      VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  rs.depthClampEnable = VK_TRUE;  // the faces beyond +-2 layers keep their order, unclipped
  rs.polygonMode = VK_POLYGON_MODE_FILL;
  rs.cullMode = VK_CULL_MODE_NONE;
  rs.lineWidth = 1.0f;
  VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  // z-fail: only faces behind the node (depth >= the layer plane) count;
  // back faces (the ray leaves a volume) +1, front faces (enters) -1, wrapping.
  VkPipelineDepthStencilStateCreateInfo ds{
      VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  ds.depthTestEnable = VK_TRUE;
  ds.depthWriteEnable = VK_FALSE;
  ds.depthCompareOp = VK_COMPARE_OP_LESS;
  ds.stencilTestEnable = VK_TRUE;
  ds.front = {VK_STENCIL_OP_KEEP, VK_STENCIL_OP_KEEP, VK_STENCIL_OP_DECREMENT_AND_WRAP,
              VK_COMPARE_OP_ALWAYS, 0xff, 0xff, 0};
  ds.back = {VK_STENCIL_OP_KEEP, VK_STENCIL_OP_KEEP, VK_STENCIL_OP_INCREMENT_AND_WRAP,
             VK_COMPARE_OP_ALWAYS, 0xff, 0xff, 0};
  ds.minDepthBounds = 0.0f;
  ds.maxDepthBounds = 1.0f;
  VkPipelineColorBlendStateCreateInfo cb{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  VkDynamicState dyn[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  VkPipelineDynamicStateCreateInfo dy{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
  dy.dynamicStateCount = 2;
  dy.pDynamicStates = dyn;
  VkGraphicsPipelineCreateInfo gp{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
  gp.stageCount = 1;  // no fragment shader: only depth and stencil are written
  gp.pStages = &stage;
  gp.pVertexInputState = &vi;
  gp.pInputAssemblyState = &ia;
  gp.pViewportState = &vp;
  gp.pRasterizationState = &rs;
  gp.pMultisampleState = &ms;
  gp.pDepthStencilState = &ds;
  gp.pColorBlendState = &cb;
  gp.pDynamicState = &dy;
  gp.layout = layout_;
  gp.renderPass = pass_;
  bool ok = true;
  for (int i = 0; i < 2 && ok; ++i) {
    // Framebuffer y follows grid axis C and x axis B; looking along +A the
    // screen is mirrored relative to looking along -A (sv_geometry.h).
    rs.frontFace = i == 0 ? VK_FRONT_FACE_COUNTER_CLOCKWISE : VK_FRONT_FACE_CLOCKWISE;
    ok = check(vkCreateGraphicsPipelines(d, VK_NULL_HANDLE, 1, &gp, nullptr, &pipe_[i]),
               "vkCreateGraphicsPipelines", why);
  }
  vkDestroyShaderModule(d, vert, nullptr);
  if (!ok) return false;

  VkCommandPoolCreateInfo cp{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  cp.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  cp.queueFamilyIndex = dev_->queue_family;
  if (!check(vkCreateCommandPool(d, &cp, nullptr, &pool_), "vkCreateCommandPool", why))
    return false;
  VkCommandBufferAllocateInfo ca{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ca.commandPool = pool_;
  ca.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ca.commandBufferCount = 1;
  if (!check(vkAllocateCommandBuffers(d, &ca, &cmd_), "vkAllocateCommandBuffers", why))
    return false;
  VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  if (!check(vkCreateFence(d, &fi, nullptr, &fence_), "vkCreateFence", why)) return false;
  if (dev_->timestamps) {
    VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = 3;
    if (!check(vkCreateQueryPool(d, &qi, nullptr, &queries_), "vkCreateQueryPool", why))
      return false;
  }
  return true;
}

bool Renderer::make_buffer(VkDeviceSize size, VkBufferUsageFlags usage, Buffer* b,
                           std::string* why) {
  VkDevice d = dev_->device;
  VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bi.size = std::max<VkDeviceSize>(size, 16);
  bi.usage = usage;
  bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  if (!check(vkCreateBuffer(d, &bi, nullptr, &b->buf), "vkCreateBuffer", why)) return false;
  VkMemoryRequirements req{};
  vkGetBufferMemoryRequirements(d, b->buf, &req);
  const uint32_t type = dev_->memory_type(
      req.memoryTypeBits, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
  if (type == UINT32_MAX) {
    *why = "vk-shadowvolume: the device has no host-visible coherent memory for buffers";
    return false;
  }
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = type;
  if (!check(vkAllocateMemory(d, &ai, nullptr, &b->mem), "vkAllocateMemory (buffer)", why))
    return false;
  if (!check(vkBindBufferMemory(d, b->buf, b->mem, 0), "vkBindBufferMemory", why)) return false;
  if (!check(vkMapMemory(d, b->mem, 0, VK_WHOLE_SIZE, 0, &b->map), "vkMapMemory", why))
    return false;
  b->size = bi.size;
  return true;
}

void Renderer::free_buffer(Buffer& b) {
  VkDevice d = dev_->device;
  if (b.buf) vkDestroyBuffer(d, b.buf, nullptr);
  if (b.mem) vkFreeMemory(d, b.mem, nullptr);  // unmaps
  b = Buffer{};
}

bool Renderer::ensure_target(int w, int h, std::string* why) {
  if (w <= tw_ && h <= th_ && image_) return true;
  free_target();
  w = std::max(w, tw_), h = std::max(h, th_);
  VkDevice d = dev_->device;
  VkImageCreateInfo ii{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ii.imageType = VK_IMAGE_TYPE_2D;
  ii.format = dev_->depth_format;
  ii.extent = {uint32_t(w), uint32_t(h), 1};
  ii.mipLevels = 1;
  ii.arrayLayers = 1;
  ii.samples = VK_SAMPLE_COUNT_1_BIT;
  ii.tiling = VK_IMAGE_TILING_OPTIMAL;
  ii.usage = VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  ii.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  if (!check(vkCreateImage(d, &ii, nullptr, &image_), "vkCreateImage", why)) return false;
  VkMemoryRequirements req{};
  vkGetImageMemoryRequirements(d, image_, &req);
  uint32_t type = dev_->memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  if (type == UINT32_MAX) type = dev_->memory_type(req.memoryTypeBits, 0);
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = type;
  if (!check(vkAllocateMemory(d, &ai, nullptr, &image_mem_), "vkAllocateMemory (stencil atlas)",
             why))
    return false;
  if (!check(vkBindImageMemory(d, image_, image_mem_, 0), "vkBindImageMemory", why)) return false;
  VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vi.image = image_;
  vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
  vi.format = dev_->depth_format;
  vi.subresourceRange = {VK_IMAGE_ASPECT_DEPTH_BIT | VK_IMAGE_ASPECT_STENCIL_BIT, 0, 1, 0, 1};
  if (!check(vkCreateImageView(d, &vi, nullptr, &view_), "vkCreateImageView", why)) return false;
  VkFramebufferCreateInfo fi{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
  fi.renderPass = pass_;
  fi.attachmentCount = 1;
  fi.pAttachments = &view_;
  fi.width = uint32_t(w);
  fi.height = uint32_t(h);
  fi.layers = 1;
  if (!check(vkCreateFramebuffer(d, &fi, nullptr, &fb_), "vkCreateFramebuffer", why))
    return false;
  if (!make_buffer(VkDeviceSize(w) * h, VK_BUFFER_USAGE_TRANSFER_DST_BIT, &readback_, why))
    return false;
  tw_ = w, th_ = h;
  return true;
}

void Renderer::free_target() {
  VkDevice d = dev_->device;
  if (fb_) vkDestroyFramebuffer(d, fb_, nullptr);
  if (view_) vkDestroyImageView(d, view_, nullptr);
  if (image_) vkDestroyImage(d, image_, nullptr);
  if (image_mem_) vkFreeMemory(d, image_mem_, nullptr);
  fb_ = VK_NULL_HANDLE, view_ = VK_NULL_HANDLE, image_ = VK_NULL_HANDLE;
  image_mem_ = VK_NULL_HANDLE;
  free_buffer(readback_);
  tw_ = th_ = 0;
}

bool Renderer::upload(uint32_t slot, const std::vector<float>& xyzw,
                      const std::vector<uint32_t>& indices, const std::vector<uint32_t>& order,
                      std::string* why) {
  auto it = volumes_.find(slot);
  if (it != volumes_.end()) {
    free_buffer(it->second.vertices), free_buffer(it->second.indices);
    volumes_.erase(it);
  }
  Volume v;
  // Written straight into the mapped memory: no second copy of the volume.
  if (!make_buffer(xyzw.size() * sizeof(float), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, &v.vertices,
                   why) ||
      !make_buffer(order.size() * 3 * sizeof(uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT,
                   &v.indices, why))
    return false;
  if (!xyzw.empty()) std::memcpy(v.vertices.map, xyzw.data(), xyzw.size() * sizeof(float));
  auto* dst = static_cast<uint32_t*>(v.indices.map);
  for (size_t t = 0; t < order.size(); ++t)
    std::memcpy(dst + 3 * t, &indices[3 * size_t(order[t])], 3 * sizeof(uint32_t));
  v.triangles = uint32_t(order.size());
  volumes_[slot] = v;
  return true;
}

void Renderer::clear_slots() {
  for (auto& [k, v] : volumes_) free_buffer(v.vertices), free_buffer(v.indices);
  volumes_.clear();
}

bool Renderer::render(uint32_t slot, const Plan& plan, const ViewDir& view,
                      const std::function<void(int, const uint8_t*, int)>& page_done,
                      std::string* why) {
  auto vol = volumes_.find(slot);
  if (vol == volumes_.end()) {
    *why = "vk-shadowvolume: internal: no volume uploaded for this light";
    return false;
  }
  if (plan.tiles.empty()) return true;
  if (!ensure_target(plan.page_w, plan.page_h, why)) return false;
  VkDevice d = dev_->device;
  const int W = tw_, H = th_;
  for (int page = 0; page < plan.pages; ++page) {
    const auto t0 = std::chrono::steady_clock::now();
    vkResetCommandBuffer(cmd_, 0);
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vkBeginCommandBuffer(cmd_, &bi);
    if (queries_) {
      vkCmdResetQueryPool(cmd_, queries_, 0, 3);
      vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, 0);
    }
    VkClearValue clear{};
    clear.depthStencil = {0.5f, uint32_t(view.far_count) & 0xffu};  // the layer plane; c(v)
    VkRenderPassBeginInfo rb{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
    rb.renderPass = pass_;
    rb.framebuffer = fb_;
    rb.renderArea = {{0, 0}, {uint32_t(W), uint32_t(H)}};
    rb.clearValueCount = 1;
    rb.pClearValues = &clear;
    vkCmdBeginRenderPass(cmd_, &rb, VK_SUBPASS_CONTENTS_INLINE);
    vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_GRAPHICS, pipe_[view.sign > 0 ? 0 : 1]);
    VkViewport viewport{0, 0, float(W), float(H), 0.0f, 1.0f};
    vkCmdSetViewport(cmd_, 0, 1, &viewport);
    VkDeviceSize offset = 0;
    vkCmdBindVertexBuffers(cmd_, 0, 1, &vol->second.vertices.buf, &offset);
    vkCmdBindIndexBuffer(cmd_, vol->second.indices.buf, 0, VK_INDEX_TYPE_UINT32);
    for (const Tile& t : plan.tiles) {
      if (t.page != page) continue;
      VkRect2D sc{{t.px, t.py}, {uint32_t(t.w), uint32_t(t.h)}};
      vkCmdSetScissor(cmd_, 0, 1, &sc);
      float m[16];
      tile_matrix(t, view, W, H, m);
      vkCmdPushConstants(cmd_, layout_, VK_SHADER_STAGE_VERTEX_BIT, 0, 64, m);
      const uint32_t n = std::min(t.triangles, vol->second.triangles);
      if (n) vkCmdDrawIndexed(cmd_, 3 * n, 1, 0, 0, 0);
      ++stats_.tiles;
      stats_.draws_triangles += n;
    }
    vkCmdEndRenderPass(cmd_);
    if (queries_) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 1);
    VkBufferImageCopy copy{};
    copy.imageSubresource = {VK_IMAGE_ASPECT_STENCIL_BIT, 0, 0, 1};
    copy.imageExtent = {uint32_t(W), uint32_t(H), 1};
    vkCmdCopyImageToBuffer(cmd_, image_, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback_.buf, 1,
                           &copy);
    VkBufferMemoryBarrier host{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
    host.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    host.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    host.srcQueueFamilyIndex = host.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    host.buffer = readback_.buf;
    host.size = VK_WHOLE_SIZE;
    vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 0,
                         nullptr, 1, &host, 0, nullptr);
    if (queries_) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 2);
    if (!check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer", why)) return false;
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd_;
    if (!check(vkQueueSubmit(dev_->queue, 1, &si, fence_), "vkQueueSubmit", why)) return false;
    if (!check(vkWaitForFences(d, 1, &fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences", why))
      return false;
    vkResetFences(d, 1, &fence_);
    stats_.submit_wait_ms += ms_since(t0);
    if (queries_) {
      uint64_t ts[3] = {};
      if (vkGetQueryPoolResults(d, queries_, 0, 3, sizeof(ts), ts, sizeof(uint64_t),
                                VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) == VK_SUCCESS) {
        const double period = dev_->props.limits.timestampPeriod * 1e-6;  // ns -> ms
        stats_.gpu_ms += double(ts[1] - ts[0]) * period;
        stats_.copy_ms += double(ts[2] - ts[1]) * period;
      }
    }
    ++stats_.passes;
    page_done(page, static_cast<const uint8_t*>(readback_.map), W);
  }
  return true;
}

Renderer::~Renderer() {
  if (!dev_ || !dev_->device) return;
  VkDevice d = dev_->device;
  vkDeviceWaitIdle(d);
  clear_slots();
  free_target();
  if (queries_) vkDestroyQueryPool(d, queries_, nullptr);
  if (fence_) vkDestroyFence(d, fence_, nullptr);
  if (pool_) vkDestroyCommandPool(d, pool_, nullptr);
  for (VkPipeline p : pipe_)
    if (p) vkDestroyPipeline(d, p, nullptr);
  if (layout_) vkDestroyPipelineLayout(d, layout_, nullptr);
  if (pass_) vkDestroyRenderPass(d, pass_, nullptr);
}

}  // namespace lmm::sv
