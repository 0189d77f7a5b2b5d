#version 330
#extension GL_ARB_texture_gather : require
// Which tiles of `tile` x `tile` pixels hold a line pixel of edges.frag's mask, one fragment a
// tile: dist_h.frag marks from them the pixels a line may reach, so that strokes.frag's brush
// runs only there. Gathers at texel corners read 2 x 2 texels a fetch; past the frame they
// clamp to its border texels, which are the tile's own.
uniform sampler2D edge_mask;
uniform int tile;

out vec4 out_tile;            // x 1 where the tile holds a line pixel

void main() {
    vec2 texel = 1.0 / vec2(textureSize(edge_mask, 0));
    ivec2 first = ivec2(gl_FragCoord.xy) * tile;
    vec4 line = vec4(0.0);
    for (int y = 1; y < tile; y += 2)
        for (int x = 1; x < tile; x += 2)
            line = max(line, textureGather(edge_mask, vec2(first + ivec2(x, y)) * texel));
    out_tile = vec4(max(max(line.x, line.y), max(line.z, line.w)), 0.0, 0.0, 1.0);
}
