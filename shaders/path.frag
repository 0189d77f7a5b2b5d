#version 330
#extension GL_ARB_texture_gather : require
// One brush stroke's ink: hidden where the surface in front of its centreline is nearer (the
// G-buffer's depth over a 3x3 window), a soft edge, and dry-brush streaks along the stroke at
// its sides and through its tail, as the brush runs dry. Written with MAX blending.
uniform sampler2D g_depth;       // linear view depth, 0 off the objects
uniform sampler2D brush_texture; // the brush's bristle streaks: x along, y across
uniform float depth_tolerance;   // relative
uniform float dry;               // 0 wet .. 1 dry

in vec2 v_centre;
in float v_depth;
in float v_across;
in float v_u;
in float v_t;
in float v_width;
in float v_ink;
out vec4 out_ink;

float luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

// Depths with off-object texels (0: cleared, no object drawn) as far beyond every surface.
vec4 far_where_cleared(vec4 d) { return mix(vec4(1e9), d, greaterThan(d, vec4(0.0))); }

void main() {
    // The 3x3 window around the centreline's pixel c as four 2x2 gathers whose union it is (each
    // at a texel corner, so the footprint is exact; max is idempotent): 4 fetches, not 9. The
    // G-buffer clamps to its edge, as the window's clamped coordinates did.
    vec2 size = vec2(textureSize(g_depth, 0));
    vec2 c = floor(v_centre) / size, texel = 1.0 / size;
    vec4 window = max(max(far_where_cleared(textureGather(g_depth, c)), far_where_cleared(textureGather(g_depth, c + vec2(texel.x, 0.0)))),
                      max(far_where_cleared(textureGather(g_depth, c + vec2(0.0, texel.y))), far_where_cleared(textureGather(g_depth, c + texel))));
    float farthest = max(max(window.x, window.y), max(window.z, window.w));
    if (v_depth > farthest * (1.0 + depth_tolerance) + 1e-4) discard;
    float half_px = 0.5 * v_width;
    float d = abs(v_across) * (half_px + 0.75);            // pixels from the centreline
    float cover = clamp(half_px - d + 0.5, 0.0, 1.0);
    if (cover <= 0.0) discard;
    float bristles = 1.0 - luminance(texture(brush_texture, vec2(v_u, 0.5 + 0.42 * v_across)).rgb);
    // Dry streaks open at the stroke's sides all along and through it in the tail, where the
    // brush runs out; the core of the body stays wet, so the stroke holds together.
    float side = smoothstep(0.3, 0.9, abs(v_across));
    float dryness = dry * clamp(side + 0.6 * smoothstep(0.6, 1.0, v_t), 0.0, 1.0);
    float floor_ink = mix(0.85, 0.1, side);                 // the wet core keeps at least 85%
    float streak = mix(1.0, floor_ink + (1.0 - floor_ink) * smoothstep(0.1, 0.6, bristles), dryness);
    out_ink = vec4(cover * streak * v_ink, 0.0, 0.0, 1.0);
}
