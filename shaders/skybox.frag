#version 330
// Section 3.2, "Paper Effect": a cube-map skybox of tiling eggshell paper drawn behind the scene.
#ifndef STAINS
#error STAINS must be defined (1 age stains by paper_age; 0 none, the faithful pipeline: no fetch)
#endif
in vec3 v_dir;
uniform samplerCube paper;
uniform vec3 paper_tint;   // 1 for the texture as is (the faithful pipeline)
uniform samplerCube stains;
uniform float paper_age;
out vec4 frag_color;

void main() {
#if STAINS
    frag_color = vec4(texture(paper, normalize(v_dir)).rgb * paper_tint
                      * (1.0 - 0.3 * paper_age * (1.0 - texture(stains, normalize(v_dir)).r)), 1.0);
#else
    frag_color = vec4(texture(paper, normalize(v_dir)).rgb * paper_tint, 1.0);
#endif
}
