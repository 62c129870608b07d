#version 450
// Shadow-volume vertices in light-mesh grid units, w = 0 for points at
// infinity. One matrix per tile maps them into that layer's orthographic
// (possibly oblique) view: pixel centres on the layer's nodes, the layer
// plane at depth 0.5 (see sv_renderer.cpp).
layout(location = 0) in vec4 position;
layout(push_constant) uniform Tile { mat4 clip_from_grid; } tile;
void main() { gl_Position = tile.clip_from_grid * position; }
