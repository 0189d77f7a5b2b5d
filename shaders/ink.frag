#version 330
// Ink on paper: diffusion (bleeding) into the fibres, granulation by the paper grain,
// atmospheric lightening with depth, then ink laid over the paper, fixed to the world/surfaces
// (triplanar on objects, the cube map behind them) or to the screen.
// Switches are defines, not uniform branches: llvmpipe runs both sides of a branch for every
// pixel, so a path a style never takes still cost its texture fetches (10 ms a bunny frame).
#ifndef PAPER_SCREEN
#error PAPER_SCREEN must be defined (1 paper fixed to the screen)
#endif
#ifndef PAPER_SURFACE
#error PAPER_SURFACE must be defined (1 on objects, the paper the colour pass laid on the surface, g_depth.yz)
#endif
#ifndef BLEED
#error BLEED must be defined (1 ink diffuses into the fibres, by `bleed` pixels)
#endif
#ifndef ATMOSPHERE
#error ATMOSPHERE must be defined (1 ink lightens with depth, by `atmosphere`)
#endif
#ifndef STAINS
#error STAINS must be defined (1 age stains by paper_age; 0 none, no fetch)
#endif
#ifndef PIXELS
#error PIXELS must be defined (1 object pixels, 2 background pixels: post.py draws the pass once for each)
#endif
// The pass is drawn once per pixel class (g_normal.w, which edges.frag or strokes.frag wrote to
// the depth the draw tests), so each pixel runs only its own side's fetches: llvmpipe ran both
// sides of the object/background branches for every pixel (the world paper's triplanar alone was
// a fifth of a 1024x768 full frame of the bunny).
uniform sampler2D ink_tex;    // from strokes.frag: ink density alone (one channel: the bleed taps filter less)
uniform sampler2D g_normal;
uniform sampler2D g_depth;
uniform sampler2D paper_flat; // the paper tile as a 2D texture
uniform samplerCube paper;
uniform mat4 inv_view;
uniform vec2 tan_half_fov;    // x: tan(fov/2) * aspect, y: tan(fov/2)
uniform float bleed;
uniform float granulation;
uniform float grain_cover;
uniform float atmosphere;
uniform vec2 depth_range;
uniform vec2 paper_stats;     // mean and spread of paper luminance, to centre the grain
uniform vec3 paper_tint;      // the paper's colour
uniform samplerCube stains;   // age stains, fixed to the world as the background paper is
uniform float paper_age;
uniform float ink_max;        // density of the darkest ink
uniform vec3 paper_mean;      // the paper tile's mean colour

in vec2 v_uv;
in vec3 v_dir;       // post.vert's view ray, skybox.vert's interpolation
out vec4 frag_color;

float luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

vec3 paper_texture(vec2 uv, ivec2 p) {
#if PAPER_SCREEN
    return texture(paper_flat, vec2(p) / vec2(textureSize(paper_flat, 0))).rgb;
#elif PIXELS == 2  // skybox.frag's texel (post.vert's v_dir): band edges leave no seam
    return texture(paper, normalize(v_dir)).rgb;
#elif PAPER_SURFACE
    return vec3(0.0);  // not reached: main() reads the surface paper on objects
#else
    vec4 n = texelFetch(g_normal, p, 0);
    float depth = texelFetch(g_depth, p, 0).x;
    vec3 pos_view = vec3((uv * 2.0 - 1.0) * tan_half_fov, -1.0) * depth;
    vec3 pos = (inv_view * vec4(pos_view, 1.0)).xyz * 1.5;     // paper tiles 1.5x per unit
    vec3 w = abs(mat3(inv_view) * n.xyz);
    w /= (w.x + w.y + w.z);
    return w.x * texture(paper_flat, pos.yz).rgb + w.y * texture(paper_flat, pos.zx).rgb
         + w.z * texture(paper_flat, pos.xy).rgb;
#endif
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec2 texel = 1.0 / vec2(textureSize(ink_tex, 0));
    vec3 paper_raw;
    float stain;
#if PAPER_SURFACE && PIXELS == 1  // laid on by the colour pass
    vec3 surface = texelFetch(g_depth, p, 0).xyz;
    paper_raw = paper_mean * surface.y / max(luminance(paper_mean), 1e-3);
    stain = surface.z;
#else
    paper_raw = paper_texture(v_uv, p);
    stain = 1.0 - texture(stains, normalize(v_dir)).r;
#endif
#if STAINS
    vec3 paper_rgb = paper_raw * paper_tint * (1.0 - 0.3 * paper_age * stain);
#else
    vec3 paper_rgb = paper_raw * paper_tint;
#endif
    float grain = clamp((luminance(paper_raw) - paper_stats.x) / max(paper_stats.y, 1e-3) * 0.5 + 0.5, 0.0, 1.0);
    float ink = texelFetch(ink_tex, p, 0).x;
#if BLEED
    {
        // 8-tap disc on two rings; the radius follows the fibres: ink runs further in lighter grain.
        float r = bleed * (0.6 + 0.8 * grain);
        float spread = 0.0;
        for (int i = 0; i < 8; ++i) {
            float a = 0.7853982 * (float(i) + 0.5);
            float rr = r * (i % 2 == 0 ? 1.0 : 0.55);
            spread += texture(ink_tex, v_uv + rr * vec2(cos(a), sin(a)) * texel).x;
        }
        ink = max(ink, 0.8 * spread / 8.0);
    }
#endif
    // Pigment settles in the darker fibres; with grain_cover it shows in washes more than where
    // dense strokes cover the grain.
    ink *= 1.0 - granulation * 0.9 * (grain - 0.5) * (1.0 - grain_cover * clamp(ink, 0.0, 1.0));
#if ATMOSPHERE && PIXELS == 1
    float depth = texelFetch(g_depth, p, 0).x;
    ink *= 1.0 - 0.7 * atmosphere * smoothstep(depth_range.x, depth_range.y, depth);
#endif
    frag_color = vec4(paper_rgb * (1.0 - ink_max * clamp(ink, 0.0, 1.0)), 1.0);
}
