#version 330
// Listing 9, in world and view space: the mesh's normalised positions go through `model`
// (a rotation), normals through mat3(model) (valid because model has no scale or shear).
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;

uniform mat4 model;
uniform mat4 view;
uniform mat4 proj;

out vec3 v_world_pos;
out vec3 v_world_normal;
out vec3 v_view_pos;
out vec3 v_view_normal;
out vec2 v_uv;
out vec3 v_model_pos;     // object space: what turns with the object (the ink look's pigment, paper)
out vec3 v_model_normal;

void main() {
    vec4 world = model * vec4(in_position, 1.0);
    v_world_pos = world.xyz;
    v_world_normal = normalize(mat3(model) * in_normal);
    v_view_pos = (view * world).xyz;
    v_view_normal = mat3(view) * v_world_normal;
    v_uv = in_uv;
    v_model_pos = in_position;
    v_model_normal = in_normal;
    gl_Position = proj * view * world;
}
