#version 330
// Screen-space line pixels from the G-buffer (the renderer's lines; the evaluation's truth is the
// geometric one of toolkit/evaluation/linetruth.py, from face normals, not this buffer):
// occluding contours (a 4-neighbour off the object, or farther than the surface's own slope
// explains) and creases (neighbouring normals more than the crease angle apart). Marks the
// nearer side only, so a line is centred on the boundary.
uniform sampler2D g_normal;   // xyz view-space normal, w = 1 on an object
uniform sampler2D g_depth;    // x linear view depth
uniform float crease_cos;
uniform float depth_jump;
uniform float pixel_angle;    // 2 tan(fov/2) / height: the angle one pixel subtends

out vec4 out_edge;            // x = 1 on a line pixel

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(g_normal, 0);
    vec4 n = texelFetch(g_normal, p, 0);
    float edge = 0.0;
    if (n.w > 0.5) {
        float d = texelFetch(g_depth, p, 0).x;
        float nz = clamp(abs(n.z), 0.1, 1.0);
        float slope = 2.0 * d * pixel_angle * sqrt(1.0 - nz * nz) / nz;  // depth change the surface explains
        ivec2 offsets[4] = ivec2[4](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));
        for (int i = 0; i < 4; ++i) {
            ivec2 q = clamp(p + offsets[i], ivec2(0), size - 1);
            vec4 nq = texelFetch(g_normal, q, 0);
            float dq = texelFetch(g_depth, q, 0).x;
            bool far = dq > d * (1.0 + depth_jump) + slope;
            bool off = nq.w < 0.5 || far;
            bool crease = nq.w > 0.5 && !far && abs(dq - d) <= d * depth_jump + slope && dot(n.xyz, nq.xyz) < crease_cos;
            if (off || crease) edge = 1.0;
        }
    }
    out_edge = vec4(edge, 0.0, 0.0, 1.0);
}
