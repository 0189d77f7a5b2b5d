#version 330
// First half of an exact windowed distance transform: per row, the signed column offset to the
// nearest line pixel within `radius`, and how many line pixels the row window holds.
uniform sampler2D edge_mask;
uniform int radius;

out vec4 out_h;               // x signed dx to nearest (1e4 if none), y count in the window

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(edge_mask, 0);
    float best = 1e4;
    float count = 0.0;
    for (int dx = -radius; dx <= radius; ++dx) {
        ivec2 q = ivec2(p.x + dx, p.y);
        if (q.x < 0 || q.x >= size.x) continue;
        if (texelFetch(edge_mask, q, 0).x > 0.5) {
            count += 1.0;
            if (abs(float(dx)) < abs(best)) best = float(dx);
        }
    }
    out_h = vec4(best, count, 0.0, 1.0);
}
