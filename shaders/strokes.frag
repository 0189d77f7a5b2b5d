#version 330
// Second half of the distance transform, then the brush stroke along the line and the ink of
// the faithful image, as one ink density (0 = paper, 1 = black).
// Switches are defines (llvmpipe runs both sides of a uniform branch for every pixel):
#ifndef SCREEN_EDGES
#error SCREEN_EDGES must be defined (1 the draw over pixels a line from the G-buffer may reach, 0 over pixels none reaches, or without lines)
#endif
#ifndef PIXEL_CLASS
#error PIXEL_CLASS must be defined (1 write each pixel's class, object or not, to depth for ink.frag; 0 edges.frag wrote it, or no ink pass)
#endif
#ifndef STROKE_BRUSH
#error STROKE_BRUSH must be defined (1 the brush texture along the lines, 0 solid)
#endif
#ifndef PATHS
#error PATHS must be defined (1 add the contour strokes' ink, path.frag)
#endif
#ifndef COMPOSE
#error COMPOSE must be defined (1 no ink pass follows: write the final colour, lines over the faithful image)
#endif
uniform sampler2D dist_h;     // from dist_h.frag
uniform sampler2D colour;     // the colour pass (over the paper skybox where lines alone are composed)
uniform sampler2D g_normal;
uniform sampler2D g_depth;
uniform sampler2D brush_texture;
uniform sampler2D path_ink;   // contour strokes (path.frag), when PATHS
uniform samplerCube paper;
uniform int radius;
uniform float line_width;
uniform float taper;
uniform float pressure;
uniform float atmosphere;
uniform float brush_length;   // pixels per brush-texture repeat along the line
uniform vec3 light_dir_view;  // unit direction to the light, view space
uniform vec2 depth_range;     // nearest and farthest object depth, for atmosphere

in vec3 v_dir;
out vec4 out_ink;             // x ink density, y 1 on an object (or the final colour, see compose)

float luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

// Ink of the line (0 = no line) at pixel p: nearest line pixel from the two-pass distance
// transform, a brush stroke across and along it, thinned at ends, where lit and with distance.
float line_ink(ivec2 p, ivec2 size, float on_object) {
    float best = 1e8;
    vec2 nearest = vec2(0.0);
    float count = 0.0;
    for (int dy = -radius; dy <= radius; ++dy) {
        int y = p.y + dy;
        if (y < 0 || y >= size.y) continue;
        vec2 h = texelFetch(dist_h, ivec2(p.x, y), 0).xy;
        count += h.y;
        float d2 = h.x * h.x + float(dy * dy);
        if (d2 < best) { best = d2; nearest = vec2(h.x, float(dy)); }
    }
    float d = sqrt(best);
    if (d > float(radius)) return 0.0;
    ivec2 q = clamp(p + ivec2(nearest), ivec2(0), size - 1);
    vec3 nq = texelFetch(g_normal, q, 0).xyz;
    float depth = texelFetch(g_depth, q, 0).x;
    float fog = smoothstep(depth_range.x, depth_range.y, depth) * atmosphere;
    float ends = clamp(count / float(2 * radius + 1), 0.0, 1.0);      // ~0.5 at a line end
    float lit = max(0.0, dot(normalize(nq), light_dir_view));
    float half_width = 0.5 * line_width * mix(1.0, ends * ends, taper)
                       * (1.0 - pressure * lit) * (1.0 - 0.6 * fog);
    float cover = clamp(half_width - d + 0.5, 0.0, 1.0);
    if (cover <= 0.0) return 0.0;
    vec2 across = d > 0.5 ? normalize(-nearest) : vec2(0.0, 1.0);
    vec2 along = vec2(-across.y, across.x);
    float side = on_object > 0.5 ? 1.0 : -1.0;
    // Across the line: the middle 40% of the brush texture (its loaded bristles); along: arc
    // position. The smoothstep keeps ink dense, with the brush's own gaps.
    vec2 uv = vec2(dot(vec2(p), along) / brush_length,
                   0.5 + 0.2 * side * clamp(d / max(half_width, 1e-3), 0.0, 1.0));
    float bristles = 1.0 - luminance(texture(brush_texture, uv).rgb);
#if STROKE_BRUSH
    float stroke = smoothstep(0.05, 0.5, bristles);
#else
    float stroke = 1.0;
#endif
    return cover * stroke * (1.0 - 0.5 * fog);
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(colour, 0);
    vec3 rgb = texelFetch(colour, p, 0).rgb;
    float on_object = texelFetch(g_normal, p, 0).w;
#if SCREEN_EDGES
    float line = line_ink(p, size, on_object);
#else
    float line = 0.0;
#endif
#if PATHS
    line = 1.0 - (1.0 - line) * (1.0 - texelFetch(path_ink, p, 0).x);
#endif
#if COMPOSE  // lines alone: the faithful image darkened by the line ink
    out_ink = vec4(rgb * (1.0 - line), 1.0);
#else
    // Ink relative to the paper under it; the 1% dead zone absorbs 8-bit rounding of the paper.
    // An opaque object's shade was computed against white paper, so the paper texture alone;
    // behind the objects there is paper alone, no ink (the renderer draws none in the bands:
    // ink.frag lays it there).
    vec3 paper_rgb = texture(paper, normalize(v_dir)).rgb;  // skybox.frag's ray (post.vert)
    float ink = on_object < 0.5 ? 0.0
              : clamp((1.0 - luminance(rgb) / max(luminance(paper_rgb), 1e-3) - 0.01) / 0.99, 0.0, 1.0);
    out_ink = vec4(1.0 - (1.0 - ink) * (1.0 - line), on_object, 0.0, 1.0);
#if PIXEL_CLASS  // for ink.frag's two draws, as edges.frag writes it
    gl_FragDepth = on_object > 0.5 ? 0.25 : 0.75;
#endif
#endif
}
