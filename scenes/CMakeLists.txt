# The benchmark scenes are generated at build time, deterministically, into
# this folder (scenes/<name>.json, meshes under scenes/generated/).
set(_scene_outputs
  ${CMAKE_CURRENT_SOURCE_DIR}/gazebo.json
  ${CMAKE_CURRENT_SOURCE_DIR}/park.json
  ${CMAKE_CURRENT_SOURCE_DIR}/garden.json)
add_custom_command(OUTPUT ${_scene_outputs}
  COMMAND gen_scenes ${CMAKE_CURRENT_SOURCE_DIR}
  DEPENDS gen_scenes
  COMMENT "Generating benchmark scenes gazebo, park, garden")
add_custom_target(scenes ALL DEPENDS ${_scene_outputs})
