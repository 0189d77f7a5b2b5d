#version 330
// Section 3.2, "Paper Effect": a cube-map skybox of tiling eggshell paper drawn behind the scene.
in vec3 v_dir;
uniform samplerCube paper;
out vec4 frag_color;

void main() {
    frag_color = vec4(texture(paper, normalize(v_dir)).rgb, 1.0);
}
