#version 330
// Full-screen triangle for the screen-space passes (edges, dist_h, strokes, ink): skybox.vert's
// triangle, and v_dir, the view ray through a pixel, interpolated from the same corner values.
// So a pass reading the paper cube map along v_dir gets skybox.frag's texel bit for bit, and a
// background pixel's paper does not depend on whether a scissor band covers it.
uniform mat4 inv_view_proj;   // inverse(proj * rotation part of view), as skybox.vert's
out vec2 v_uv;
out vec3 v_dir;

void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    v_uv = p;
    vec4 world = inv_view_proj * vec4(p * 2.0 - 1.0, 1.0, 1.0);
    v_dir = world.xyz / world.w;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
