#version 330
// First half of an exact windowed distance transform: per row, the signed column offset to the
// nearest line pixel within `radius`, and how many line pixels the row window holds. And each
// pixel's class for strokes.frag's two draws, to depth: 0.25 where a line may be within reach
// (a tile of line_tiles.frag meets the (2 radius + 1)^2 window about the pixel), else 0.75.
uniform sampler2D edge_mask;
uniform sampler2D line_tiles; // x 1 on a tile holding a line pixel
uniform int radius;
uniform int tile_shift;       // line_tiles' tile size in pixels is 1 << tile_shift

out vec4 out_h;               // x signed dx to nearest (1e4 if none), y count in the window

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(edge_mask, 0);
    // The window is at most a tile wide (post.line_tile): it meets the tiles of its corners only.
    // Tiles by shifts: llvmpipe divides integers one lane at a time (that and a loop over the
    // tiles cost 6 ms a 1024x768 frame).
    ivec2 low = max(p - radius, ivec2(0)) >> tile_shift, high = min(p + radius, size - 1) >> tile_shift;
    float near = max(max(texelFetch(line_tiles, low, 0).x, texelFetch(line_tiles, high, 0).x),
                     max(texelFetch(line_tiles, ivec2(low.x, high.y), 0).x,
                         texelFetch(line_tiles, ivec2(high.x, low.y), 0).x));
    // The row window only where a line is near (elsewhere it holds no line pixel: best 1e4, count
    // 0), by the loop's bound, not an `if`: llvmpipe runs an `if`'s body for all lanes even when
    // none takes it, but runs a loop's body once and then only while a lane is still in the loop,
    // so a vector of pixels far from lines reads 1 texel, not 2 radius + 1 (9.0 -> 5.3 ms a bunny frame).
    int reach = near > 0.5 ? radius : -1;
    float best = 1e4;
    float count = 0.0;
    for (int dx = -reach; dx <= reach; ++dx) {
        ivec2 q = ivec2(p.x + dx, p.y);
        if (q.x < 0 || q.x >= size.x) continue;
        if (texelFetch(edge_mask, q, 0).x > 0.5) {
            count += 1.0;
            if (abs(float(dx)) < abs(best)) best = float(dx);
        }
    }
    out_h = vec4(best, count, 0.0, 1.0);
    gl_FragDepth = near > 0.5 ? 0.25 : 0.75;
}
