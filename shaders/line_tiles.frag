#version 330
// Which tiles of `tile` x `tile` pixels hold a line pixel of edges.frag's mask, one fragment a
// tile: dist_h.frag marks from them the pixels a line may reach, so that strokes.frag's brush
// runs only there.
uniform sampler2D edge_mask;
uniform int tile;

out vec4 out_tile;            // x 1 where the tile holds a line pixel

void main() {
    ivec2 size = textureSize(edge_mask, 0);
    ivec2 first = ivec2(gl_FragCoord.xy) * tile;
    ivec2 last = min(first + tile, size);
    float line = 0.0;
    for (int y = first.y; y < last.y; ++y)
        for (int x = first.x; x < last.x; ++x)
            line = max(line, texelFetch(edge_mask, ivec2(x, y), 0).x);
    out_tile = vec4(line, 0.0, 0.0, 1.0);
}
