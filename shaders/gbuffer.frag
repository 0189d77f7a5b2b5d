#version 330
// The scene G-buffer in a pass of its own, where a colour pass may discard fragments (alpha
// skip): view-space normal and linear depth of the front-most surface for the screen-space
// passes (depth test on, no blending, no discard). Evaluation's reference pass is truth.frag.
in vec3 v_view_pos;
in vec3 v_view_normal;

layout(location = 0) out vec4 out_normal;   // xyz view-space unit normal, w = 1 on the object
layout(location = 1) out vec4 out_depth;    // x linear depth along the view axis (y, z: unused here)

void main() {
    out_normal = vec4(normalize(v_view_normal), 1.0);
    out_depth = vec4(-v_view_pos.z, 0.0, 0.0, 1.0);
}
