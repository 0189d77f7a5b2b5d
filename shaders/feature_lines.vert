#version 330
// Object-space feature edges (and the mesh's depth beneath them) for the geometric line truth.
// `pull` scales the view-space position towards the eye: same pixel, slightly nearer, so an
// edge lying on the surface passes the depth test while hidden edges still fail it.
in vec3 in_position;

uniform mat4 model;
uniform mat4 view;
uniform mat4 proj;
uniform float pull;

void main() {
    vec4 p = view * model * vec4(in_position, 1.0);
    gl_Position = proj * vec4(p.xyz * (1.0 - pull), 1.0);
}
