"""Shared fixtures: one EGL context per session, a GL-error check around each GL test."""

from __future__ import annotations

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / "shared"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--regen-golden", action="store_true", help="rewrite tests/golden/*.png")


@pytest.fixture(scope="session", autouse=True)
def _cache(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Build catalogue meshes into a per-session cache unless SUMIE_CACHE is set."""
    import os

    os.environ.setdefault("SUMIE_CACHE", str(tmp_path_factory.mktemp("sumie-cache")))


@pytest.fixture(scope="session")
def ctx():
    from toolkit.rendering.gl import create_context

    context = create_context()
    yield context
    context.release()


@pytest.fixture()
def gl(ctx):
    """The session context, with GL errors checked after the test."""
    from toolkit.rendering.gl import make_current

    make_current(ctx)
    _ = ctx.error
    yield ctx
    make_current(ctx)
    assert ctx.error == "GL_NO_ERROR"


@pytest.fixture(scope="session")
def small_renderer(ctx):
    from toolkit.rendering.renderer import Renderer

    return Renderer(ctx, 160, 120)


@pytest.fixture(scope="session")
def is_llvmpipe(ctx) -> bool:
    from toolkit.rendering.gl import make_current

    make_current(ctx)
    return "llvmpipe" in ctx.info["GL_RENDERER"]


@pytest.fixture(scope="session")
def references_dir() -> Path:
    return SHARED / "references"
