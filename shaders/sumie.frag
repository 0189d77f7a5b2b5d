#version 330
// The dissertation's final fragment shader (listing 8), with its equations made explicit.
// Switches are compile-time defines, each required (an undefined switch is a compile error):
#ifndef OUTLINE_TEXTURE
#error OUTLINE_TEXTURE must be defined (1 brush-stroke edges, 0 solid colour)
#endif
#ifndef CEL_SHADER
#error CEL_SHADER must be defined (1 table 3.1 cel shader, 0 tone texture)
#endif
#ifndef TONE_MIN
#error TONE_MIN must be defined (1 Kang's min form, listing 3; 0 clamp fix, listing 4)
#endif
#ifndef MODEL_TEXTURE
#error MODEL_TEXTURE must be defined (1 multiply by model texture luminance, listing 5)
#endif
#ifndef NONGDAM
#error NONGDAM must be defined (1 Park et al.'s eq. 2.10 alpha term)
#endif
#ifndef INTERIOR
#error INTERIOR must be defined (1 shade the interior, 0 listing 1's white interior: edges alone)
#endif
#ifndef WASH
#error WASH must be defined (1 soft ink washes with wet edges instead of bands or the tone texture)
#endif
#ifndef PAPER_OBJECT
#error PAPER_OBJECT must be defined (1 paper grain and stains on the surface, for ink.frag, in the G-buffer)
#endif
#ifndef LISTING8
#error LISTING8 must be defined (1 reproduce listing 8's sphere map and edge test literally)
#endif
#ifndef OUTLINE
#error OUTLINE must be defined (0: both outline thicknesses are 0, so eq. 2.1 selects no pixel; its branch is compiled out, since llvmpipe runs both sides of a branch)
#endif

in vec3 v_world_pos;
in vec3 v_world_normal;
in vec3 v_view_pos;
in vec3 v_view_normal;
in vec2 v_uv;
in vec3 v_model_pos;
in vec3 v_model_normal;

uniform mat4 view;
uniform vec3 light_pos;        // world space
uniform vec3 view_pos;         // world space camera position
uniform vec3 nongdam_center;   // view space, eq. 2.10's C

uniform float unlit_outline;
uniform float lit_outline;
uniform float solid_outline_color;
uniform float wobble;
uniform float texture_luminance;
uniform float alpha_threshold;
uniform float alpha_skip;
uniform float wet_edge;
uniform float turbulence;

uniform sampler2D brush_texture;
uniform sampler2D mesh_texture;   // 1x1 white when the mesh has none (listing 8 samples it regardless)
uniform sampler2D tone_texture;
uniform float tone_size;          // texels along u
uniform sampler2D surface_paper;  // PAPER_OBJECT: paper luminance tiled 2 x 2 (r) and the stains (g), laid on the surface

layout(location = 0) out vec4 frag_color;
// The screen-space passes' G-buffer, written here when they run (multiple render targets; an
// attachment-less framebuffer drops them): as gbuffer.frag, view-space normal (w = 1 on the
// object) and linear depth. Alpha 1, so blending leaves them the front-most surface's values.
layout(location = 1) out vec4 gbuffer_normal;
layout(location = 2) out vec4 gbuffer_depth;

// Table 3.1: ten grey levels chosen by light intensity (listing 8, lines 66-107).
vec4 cel_shade(float intensity) {
    if (intensity > 0.6) return vec4(vec3(1.0), 1.0);
    if (intensity > 0.525) return vec4(vec3(0.89), 1.0);
    if (intensity > 0.475) return vec4(vec3(0.8), 1.0);
    if (intensity > 0.4) return vec4(vec3(0.737), 1.0);
    if (intensity > 0.325) return vec4(vec3(0.6235), 1.0);
    if (intensity > 0.275) return vec4(vec3(0.43), 1.0);
    if (intensity > 0.2) return vec4(vec3(0.321), 1.0);
    if (intensity > 0.125) return vec4(vec3(0.2313), 1.0);
    if (intensity > 0.075) return vec4(vec3(0.098), 1.0);
    return vec4(vec3(0.0), 1.0);
}

// Sphere-map coordinates of the brush texture, eq. 2.2-2.4 (or listing 8's literal code).
vec2 sphere_map_uv() {
#if LISTING8
    // Listing 8, lines 46-52: normal transformed with w = 1 (picks up the view translation),
    // r = 2(n.v)(n - v), and `+ 1/2` is integer division in GLSL, i.e. + 0.
    vec3 norm_view = (view * vec4(v_world_normal, 1.0)).xyz;
    vec3 vee = normalize(view_pos - v_world_pos);
    vec3 r = 2.0 * dot(norm_view, vee) * (norm_view - vee);
    float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));
    return vec2(r.x / m, r.y / m);
#else
    vec3 n = normalize(v_view_normal);
    vec3 v = normalize(-v_view_pos);
    vec3 r = 2.0 * dot(n, v) * n - v;                                 // eq. 2.2
    float m = 2.0 * sqrt(r.x * r.x + r.y * r.y + (r.z + 1.0) * (r.z + 1.0));  // eq. 2.3
    return vec2(r.x / m + 0.5, r.y / m + 0.5);                        // eq. 2.4
#endif
}

#if WASH
// Value noise in object space (it turns with the object): pigment turbulence. The lattice points
// are hashed in integers (a PCG step, after Jarzynski and Olano 2020, "Hash Functions for GPU
// Rendering"), exact on every driver: fract(sin(x) * 43758.5453) moved by more than 0.1 at 75%
// of these points when the sine's argument is reduced in float32, as GPUs' fast sine does.
float hash3(vec3 p) {
    uvec3 q = uvec3(ivec3(p));
    uint state = (q.x * 73856093u ^ q.y * 19349663u ^ q.z * 83492791u) * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return float((word >> 22u) ^ word) * (1.0 / 4294967296.0);
}
float noise3(vec3 p) {
    vec3 i = floor(p), f = fract(p);
    f = f * f * (3.0 - 2.0 * f);
    return mix(mix(mix(hash3(i), hash3(i + vec3(1, 0, 0)), f.x), mix(hash3(i + vec3(0, 1, 0)), hash3(i + vec3(1, 1, 0)), f.x), f.y),
               mix(mix(hash3(i + vec3(0, 0, 1)), hash3(i + vec3(1, 0, 1)), f.x), mix(hash3(i + vec3(0, 1, 1)), hash3(i + vec3(1, 1, 1)), f.x), f.y), f.z);
}

// Ink density of a first pale wash over the whole form and three more laid over it, each a soft layer where the form turns
// from the light past its threshold, with pigment pooled in a band of a few pixels inside its
// border (wet-edge darkening; fwidth makes the band a screen width on any tessellation). The
// darkest layer is an accent where the surface faces away.
float wash_density(float intensity) {
    float dark = 0.5 - 0.5 * intensity;                                  // 0 lit .. 1 facing away
    dark += turbulence * 0.22 * (noise3(v_model_pos * 7.0) + 0.5 * noise3(v_model_pos * 19.0) - 0.75);
    const vec3 threshold = vec3(0.2, 0.42, 0.66);
    const vec3 ink = vec3(0.12, 0.14, 0.2);
    float pixel = max(fwidth(dark), 1e-4);
    float density = 0.3;                                                 // the first wash: all of the form
    for (int k = 0; k < 3; ++k) {
        float soft = 0.035;
        float layer = smoothstep(threshold[k] - soft, threshold[k] + soft, dark);
        float inside = (dark - threshold[k] - soft) / (3.0 * pixel);     // pixels inside the border / 3
        float pooled = wet_edge * layer * exp(-inside * inside);
        density += ink[k] * layer + 0.12 * pooled;
    }
    return min(density, 0.75);
}
#endif

#if PAPER_OBJECT
// Paper luminance and stain on the surface, triplanar in object space (1.5 paper tiles per unit
// as ink.frag's world paper, the stains at half that frequency): it turns with the object, so a
// turntable's paper does not swim. One RG tile holds both (texture_set.surface_paper_levels):
// three fetches, not six.
vec2 paper_and_stain() {
    vec3 w = abs(normalize(v_model_normal));
    w /= (w.x + w.y + w.z);
    vec3 p = v_model_pos * 0.75;
    vec2 both = w.x * texture(surface_paper, p.yz).rg + w.y * texture(surface_paper, p.zx).rg
              + w.z * texture(surface_paper, p.xy).rg;
    return vec2(both.x, 1.0 - both.y);
}
#endif

void main() {
    gbuffer_normal = vec4(normalize(v_view_normal), 1.0);
#if PAPER_OBJECT
    gbuffer_depth = vec4(-v_view_pos.z, paper_and_stain(), 1.0);
#else
    gbuffer_depth = vec4(-v_view_pos.z, 0.0, 0.0, 1.0);
#endif
    vec3 n = normalize(v_world_normal);
    vec3 l = normalize(light_pos - v_world_pos);
    vec3 v = normalize(view_pos - v_world_pos);
    float intensity = dot(l, n);                                      // eq. 2.5 / 2.6
    float n_dot_v = dot(v, n);
    float thickness = mix(unlit_outline, lit_outline, max(0.0, dot(n, l)));
#if !OUTLINE
    bool edge = false;
#elif LISTING8
    bool edge = n_dot_v < thickness;                                   // listing 8, line 56
#else
    bool edge = 0.0 <= n_dot_v && n_dot_v <= thickness;               // eq. 2.1 with eq. 3.1
#endif

    vec4 color;
    if (edge) {
#if OUTLINE_TEXTURE
        vec2 uv = sphere_map_uv();
        color = clamp(texture(brush_texture, uv + uv * wobble), 0.0, 1.0);  // eq. 3.2, listing 2
#else
        color = vec4(vec3(solid_outline_color), 1.0);
#endif
    } else {
#if !INTERIOR
        color = vec4(1.0);                                            // listing 1: edges alone
#elif WASH
        float wash_light = intensity;
#if MODEL_TEXTURE
        wash_light *= texture_luminance * dot(texture(mesh_texture, v_uv).rgb, vec3(0.2126729, 0.7151522, 0.0721750));
#endif
        color = vec4(vec3(1.0 - wash_density(wash_light)), 1.0);
#elif CEL_SHADER
        color = cel_shade(intensity);
#else
        vec3 diffuse = texture(mesh_texture, v_uv).rgb;
        float s = intensity * (0.3 * diffuse.r + 0.59 * diffuse.g + 0.11 * diffuse.b);
#if TONE_MIN
        float tone_u = min(s, 1.0);                                   // eq. 2.9, listing 3
#else
        float tone_u = clamp(s, 0.0, 1.0);                            // listing 4
#endif
        // u in [0, 1] spans first to last texel centre (no blend with the far end at u = 0),
        // while u outside [0, 1] still wraps as the repeating texture of figure 3.7 does.
        color = texture(tone_texture, vec2(tone_u * (tone_size - 1.0) / tone_size + 0.5 / tone_size, 0.5));
#endif
#if MODEL_TEXTURE && INTERIOR && !WASH
        vec3 model_rgb = texture(mesh_texture, v_uv).rgb;             // listing 5 (Rec. 709 luminance)
        float bw = texture_luminance * dot(model_rgb, vec3(0.2126729, 0.7151522, 0.0721750));
        color = color * vec4(vec3(bw), 1.0);
#endif
    }

    float avg_color = clamp((color.r + color.g + color.b) / 3.0, 0.0, 1.0);   // eq. 3.4, listing 8
    if (avg_color <= alpha_threshold) {
        color.a = clamp(1.0 - avg_color, 0.0, 1.0);
    }
#if NONGDAM
    color.a *= clamp(dot(v_view_pos - nongdam_center, normalize(v_view_normal)), 0.0, 1.0);  // eq. 2.10
#endif
    if (color.a < alpha_skip) {
        discard;
    }
    frag_color = color;
}
