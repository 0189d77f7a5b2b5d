"""Cached arrays: built once, read after, built again when unreadable; a large mesh's screen hull
comes from the cache and equals a fresh one."""

from __future__ import annotations

import numpy as np

from toolkit.cache import array_hash, cached_array


def test_cached_array_is_built_once_per_key_and_again_when_unreadable(tmp_path, monkeypatch):
    monkeypatch.setenv("SUMIE_CACHE", str(tmp_path))
    calls = []

    def build() -> np.ndarray:
        calls.append(1)
        return np.arange(6.0).reshape(2, 3)

    first, again = cached_array("things", "k1", build), cached_array("things", "k1", build)
    assert len(calls) == 1 and np.array_equal(first, again)
    (tmp_path / "things" / "k1.npy").write_bytes(b"not an array")  # e.g. a file someone else wrote
    assert np.array_equal(cached_array("things", "k1", build), first) and len(calls) == 2
    assert np.array_equal(np.load(tmp_path / "things" / "k1.npy"), first)  # written again
    cached_array("things", "k2", build)
    assert len(calls) == 3 and sorted(p.name for p in (tmp_path / "things").iterdir()) == ["k1.npy", "k2.npy"]


def test_a_cache_that_cannot_be_written_still_gives_the_array(tmp_path, monkeypatch):
    # A render must not fail for its cache: under a file, the cache folder cannot be made.
    (tmp_path / "file").write_text("")
    monkeypatch.setenv("SUMIE_CACHE", str(tmp_path / "file" / "cache"))
    assert np.array_equal(cached_array("things", "k", lambda: np.ones(3)), np.ones(3))


def test_no_cache_that_cannot_be_written_fails_a_mesh_or_a_preprocessing_run(tmp_path, monkeypatch):
    # The same rule for every cache: the catalogue's meshes and preprocessed cells as well.
    from toolkit.mesh.catalog import get_mesh
    from toolkit.preprocessing.recipes import parse_step, run_steps

    (tmp_path / "file").write_text("")
    monkeypatch.setenv("SUMIE_CACHE", str(tmp_path / "file" / "cache"))
    mesh = get_mesh("bunny-2503")  # a cached catalogue entry
    assert mesh.vertex_count > 0
    out, reports = run_steps(get_mesh("cow"), [parse_step("decimate:ratio=0.5")])
    assert 0 < out.face_count < get_mesh("cow").face_count and len(reports) == 1


def test_array_hash_tells_values_shapes_and_order_apart():
    a = np.arange(6, dtype=np.float32)
    assert array_hash(a.reshape(2, 3)) == array_hash(a.reshape(2, 3).copy())
    assert len({array_hash(a.reshape(2, 3)), array_hash(a.reshape(3, 2)), array_hash(a[::-1]),
                array_hash(a), array_hash(a + 1)}) == 5
    assert array_hash(a, None) == array_hash(a)  # None (a mesh without UVs or texture) is skipped


def test_a_large_meshs_screen_hull_is_cached_and_equals_qhulls(gl, tmp_path, monkeypatch):
    # Above HULL_FROM vertices a mesh's screen extremes are its 3D hull's vertices; SciPy's
    # import and Qhull cost 0.7 s of every ink start of the 855k airplane, so the hull is kept.
    import scipy.spatial

    from toolkit.mesh.catalog import get_mesh
    from toolkit.rendering.region import hull_and_facets
    from toolkit.rendering.renderer import HULL_FROM, Renderer

    mesh = get_mesh("sphere-58082")  # from the session's catalogue cache
    monkeypatch.setenv("SUMIE_CACHE", str(tmp_path))
    runs = []
    monkeypatch.setattr(scipy.spatial, "ConvexHull", lambda points, _hull=scipy.spatial.ConvexHull: runs.append(
        len(points)) or _hull(points))
    assert mesh.vertex_count > HULL_FROM
    with Renderer(gl, 64, 48) as renderer:
        fresh = renderer.upload(mesh)
        built = fresh.extremes
        assert len(list((tmp_path / "hulls").glob("*.npy"))) == 1
        cached = renderer.upload(mesh)  # a new GpuMesh: its extremes read from the cache
        assert np.array_equal(cached.extremes, built)
        # Its hull's triangles too (the silhouette's): Qhull's, read back by the next mesh.
        triangles = fresh.silhouette.corners
        assert len(list((tmp_path / "hull-facets").glob("*.npy"))) == 1
        assert np.array_equal(cached.silhouette.corners, triangles) and len(triangles) > len(built)
        fresh.release()
        cached.release()
    # One Qhull run made both (a second over the hull's points doubled a dense mesh's first frame)
    assert runs == [mesh.vertex_count]
    expected, _ = hull_and_facets(mesh.vertices.astype(np.float64))
    assert np.array_equal(built[:, :3], expected) and np.all(built[:, 3] == 1)
    assert 3 < len(expected) < mesh.vertex_count
