#version 330
// 1 where a visible feature edge is rasterised, 0 for the depth-only surface pass.
uniform float value;

out vec4 out_line;

void main() {
    out_line = vec4(value, 0.0, 0.0, 1.0);
}
