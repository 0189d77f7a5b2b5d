#version 330
// Evaluation's reference pass (Renderer.gbuffer): linear depth and face id of the front-most
// surface, and whether it faces the camera (view-space normal z > facing_z), the one thing
// evaluation reads of the normals (depth test on, no blending, no discard; 0 off the object).
// Float32 holds integers exactly below 2^24: a mesh with fewer faces gets one RG32F target,
// the id signed by facing (two RGBA32F targets of normals and ids made the pass 1.45x); a
// larger one (up to MAX_FACES) gets the id's low 24 bits and the rest in two channels of RGBA32F.
#ifndef WIDE_IDS
#error WIDE_IDS must be defined (1 face ids of 2^24 and more: RGBA32F, the id in two channels)
#endif
in vec3 v_view_pos;
in vec3 v_view_normal;

uniform float facing_z;

#if WIDE_IDS
layout(location = 0) out vec4 out_truth;  // depth, (id + 1) mod 2^24, (id + 1) / 2^24, 2 facing or 1
#else
layout(location = 0) out vec2 out_truth;  // depth, +-(id + 1), positive where facing
#endif

void main() {
    int id = gl_PrimitiveID + 1;
    bool facing = normalize(v_view_normal).z > facing_z;
#if WIDE_IDS
    out_truth = vec4(-v_view_pos.z, float(id & 0xFFFFFF), float(id >> 24), facing ? 2.0 : 1.0);
#else
    out_truth = vec2(-v_view_pos.z, facing ? float(id) : -float(id));
#endif
}
