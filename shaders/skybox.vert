#version 330
// Full-screen triangle; the direction through each pixel samples the paper cube map.
uniform mat4 inv_view_proj;   // inverse(proj * rotation part of view)
out vec3 v_dir;

void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2) * 2.0 - 1.0;
    vec4 world = inv_view_proj * vec4(p, 1.0, 1.0);
    v_dir = world.xyz / world.w;
    gl_Position = vec4(p, 1.0, 1.0);
}
