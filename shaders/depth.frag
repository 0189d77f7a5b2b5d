#version 330
// The depth pre-pass alone (depth_prepass with no screen-space pass to feed): depth only, no
// colour targets, so the colour pass after it shades only the front-most surface.
void main() {
}
