# The `vk-shadowvolume` visibility module (README.md): headless Vulkan, GLSL
# compiled to SPIR-V at build time and embedded. Skipped, with a message,
# when the Vulkan headers or glslangValidator are missing.
find_package(Vulkan QUIET)  # headers only: the loader is opened at run time
find_program(GLSLANG_VALIDATOR glslangValidator)
if(NOT Vulkan_INCLUDE_DIR OR NOT GLSLANG_VALIDATOR)
  message(STATUS "vk-shadowvolume: not built (needs the Vulkan headers and glslangValidator; "
                 "Debian: libvulkan-dev glslang-tools)")
  return()
endif()

set(VK_SV_GEN ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${VK_SV_GEN}/volume_vert.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${VK_SV_GEN}
  COMMAND ${GLSLANG_VALIDATOR} -V --vn volume_vert_spv -o ${VK_SV_GEN}/volume_vert.h
          ${CMAKE_CURRENT_SOURCE_DIR}/shaders/volume.vert
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/volume.vert
  COMMENT "glslangValidator: shaders/volume.vert -> SPIR-V header"
  VERBATIM)

add_library(lmm_module_vk_shadowvolume MODULE
  vk_shadowvolume_module.cpp vk_loader.cpp vk_device.cpp sv_renderer.cpp sv_geometry.cpp
  layer_plan.cpp ${VK_SV_GEN}/volume_vert.h)
target_include_directories(lmm_module_vk_shadowvolume PRIVATE
  ${CMAKE_SOURCE_DIR} ${Vulkan_INCLUDE_DIR} ${VK_SV_GEN})
target_link_libraries(lmm_module_vk_shadowvolume PRIVATE ${CMAKE_DL_LIBS})
# The silhouette library (silhouette/, CGAL) may be added after backends/:
# link it by name when its folder has a build; else the per-triangle volume.
if(EXISTS ${CMAKE_SOURCE_DIR}/silhouette/CMakeLists.txt)
  target_link_libraries(lmm_module_vk_shadowvolume PRIVATE lmm_silhouette)
  target_compile_definitions(lmm_module_vk_shadowvolume PRIVATE LMM_VK_HAVE_SILHOUETTE)
endif()
set_target_properties(lmm_module_vk_shadowvolume PROPERTIES
  PREFIX ""
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${LMM_MODULE_OUTPUT_DIR})
install(TARGETS lmm_module_vk_shadowvolume LIBRARY DESTINATION lib/lmm/modules)
