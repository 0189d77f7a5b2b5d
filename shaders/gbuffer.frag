#version 330
// Reference pass for evaluation: view-space normal, linear depth and face id of the front-most
// surface (depth test on, no blending, no discard).
in vec3 v_world_pos;
in vec3 v_world_normal;
in vec3 v_view_pos;
in vec3 v_view_normal;
in vec2 v_uv;

layout(location = 0) out vec4 out_normal;   // xyz view-space unit normal, w = 1 on the object
layout(location = 1) out vec4 out_depth;    // x linear depth along the view axis, y face id + 1

void main() {
    vec3 n = normalize(v_view_normal);
    out_normal = vec4(n, 1.0);
    out_depth = vec4(-v_view_pos.z, float(gl_PrimitiveID + 1), 0.0, 1.0);
}
