#version 330
// Depth-only pre-pass: lays down the front-most surface so the colour pass shades nothing behind it.
out vec4 frag_color;

void main() {
    frag_color = vec4(0.0);
}
