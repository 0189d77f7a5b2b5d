"""The washes' value noise hashes its lattice points in integers: the same values on every driver."""

from __future__ import annotations

import re

import numpy as np

from toolkit.resources import SHADER_DIR

FRAG = """#version 330
uniform vec3 origin;
out vec4 value;
{hash}
void main() {{
    ivec2 p = ivec2(gl_FragCoord.xy);
    value = vec4(hash3(origin + vec3(p.x % 23, p.x / 23, p.y)), 0.0, 0.0, 1.0);
}}
"""
QUAD = "#version 330\nvoid main() { gl_Position = vec4(vec2(gl_VertexID & 1, gl_VertexID >> 1) * 4.0 - 1.0, 0.0, 1.0); }"


def pcg_hash(q: np.ndarray) -> np.ndarray:
    """sumie.frag's hash3 of integer lattice points (N, 3), in NumPy's wrapping uint32 arithmetic."""
    q = q.astype(np.int64).astype(np.uint32)
    with np.errstate(over="ignore"):
        state = (q[:, 0] * np.uint32(73856093) ^ q[:, 1] * np.uint32(19349663) ^ q[:, 2] * np.uint32(83492791)) \
            * np.uint32(747796405) + np.uint32(2891336453)
        word = ((state >> ((state >> np.uint32(28)) + np.uint32(4))) ^ state) * np.uint32(277803737)
    return ((word >> np.uint32(22)) ^ word).astype(np.float32) * np.float32(1 / 4294967296)


def test_the_shipped_hash_is_integer_exact(gl):
    # Every lattice point the washes sample on the unit box (object space x 7 and x 19: -11..11
    # on each axis, 12,167 points), hashed by the shader's own function, against the same
    # integer steps on the CPU: bit for bit, as on any driver that follows GLSL's uint rules.
    source = (SHADER_DIR / "sumie.frag").read_text()
    hash3 = re.search(r"float hash3\(vec3 p\) \{.*?\n\}", source, re.S).group(0)
    program = gl.program(vertex_shader=QUAD, fragment_shader=FRAG.format(hash=hash3))
    program["origin"].value = (-11.0, -11.0, -11.0)
    fbo = gl.framebuffer(color_attachments=[gl.texture((23 * 23, 23), 1, dtype="f4")])
    fbo.use()
    vao = gl.vertex_array(program, [])
    vao.render(vertices=3)
    got = np.frombuffer(fbo.read(components=1, dtype="f4"), np.float32).reshape(23, 23 * 23)
    z, x = np.mgrid[0:23, 0:23 * 23]
    points = np.stack([x % 23, x // 23, z], axis=-1).reshape(-1, 3) - 11
    assert np.array_equal(got.reshape(-1), pcg_hash(points))
    assert 0.45 < got.mean() < 0.55 and got.min() >= 0.0 and got.max() < 1.0  # spread over [0, 1)
    vao.release()
    program.release()
