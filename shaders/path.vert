#version 330
// Brush strokes along linked contour chains (toolkit/rendering/paths.py builds the triangles):
// positions in pixels, each vertex carrying its centreline point for the visibility test.
in vec2 in_pos;       // pixels, bottom-left origin
in vec2 in_centre;    // the stroke's centreline point at this vertex, pixels
in float in_depth;    // its linear view depth
in float in_across;   // -1 .. 1 across the stroke
in float in_u;        // arc length in brush-texture repeats
in float in_t;        // 0 .. 1 along the stroke
in float in_width;    // pixels
in float in_ink;      // 0 .. 1: paler with depth

uniform vec2 size;

out vec2 v_centre;
out float v_depth;
out float v_across;
out float v_u;
out float v_t;
out float v_width;
out float v_ink;

void main() {
    v_centre = in_centre;
    v_depth = in_depth;
    v_across = in_across;
    v_u = in_u;
    v_t = in_t;
    v_width = in_width;
    v_ink = in_ink;
    gl_Position = vec4(in_pos / size * 2.0 - 1.0, 0.0, 1.0);
}
