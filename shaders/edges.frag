#version 330
#extension GL_ARB_texture_gather : require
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
        // The depths of p and its 4-neighbours by two gathers at p's lower-left and upper-right
        // texel corners (GL's order: (i0, j1), (i1, j1), (i1, j0), (i0, j0)): 2 fetches, not 5;
        // the G-buffer clamps to its edge as the neighbours' clamped coordinates did.
        vec2 texel = 1.0 / vec2(size);
        vec4 low = textureGather(g_depth, vec2(p) * texel);             // left, p, below, -
        vec4 high = textureGather(g_depth, vec2(p + 1) * texel);        // above, -, right, p
        float d = low.y;
        float nz = clamp(abs(n.z), 0.1, 1.0);
        float slope = 2.0 * d * pixel_angle * sqrt(1.0 - nz * nz) / nz;  // depth change the surface explains
        ivec2 offsets[4] = ivec2[4](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));
        float depths[4] = float[4](high.z, low.x, high.x, low.z);
        for (int i = 0; i < 4; ++i) {
            ivec2 q = clamp(p + offsets[i], ivec2(0), size - 1);
            vec4 nq = texelFetch(g_normal, q, 0);
            float dq = depths[i];
            bool far = dq > d * (1.0 + depth_jump) + slope;
            bool off = nq.w < 0.5 || far;
            bool crease = nq.w > 0.5 && !far && abs(dq - d) <= d * depth_jump + slope && dot(n.xyz, nq.xyz) < crease_cos;
            if (off || crease) edge = 1.0;
        }
    }
    out_edge = vec4(edge, 0.0, 0.0, 1.0);
    gl_FragDepth = n.w > 0.5 ? 0.25 : 0.75;  // the pixel's class for ink.frag's two draws (post.py)
}
