#version 330
// Evaluation's reference pass (Renderer.gbuffer): linear depth and face id of the front-most
// surface in one RG32F target (depth test on, no blending, no discard). The face id's sign
// carries whether the surface faces the camera (view-space normal z > facing_z), the one thing
// evaluation reads of the normals: a second RGBA32F target for that bit made the pass 1.45x.
in vec3 v_view_pos;
in vec3 v_view_normal;

uniform float facing_z;

layout(location = 0) out vec2 out_truth;  // x linear depth along the view axis, y +-(face id + 1); 0 off the object

void main() {
    float id = float(gl_PrimitiveID + 1);
    out_truth = vec2(-v_view_pos.z, normalize(v_view_normal).z > facing_z ? id : -id);
}
