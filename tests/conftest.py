"""Shared fixtures: one headless renderer per backend for the whole session.

In CI (CI=true) nothing may skip: a skip there is turned into a failure, so a missing system
package shows up as red rather than as a quietly smaller test run.
"""

from __future__ import annotations

import os

import pytest
from raymarch import Renderer
from raymarch.gl.context import ContextError

IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


def _renderer(backend: str):
    try:
        return Renderer(backend=backend)
    except ContextError as error:
        pytest.skip(f"{backend} backend unavailable here: {error}")


@pytest.fixture(scope="session")
def renderer():
    r = _renderer("egl")
    yield r
    r.release()


@pytest.fixture(scope="session")
def osmesa_renderer():
    r = _renderer("osmesa")
    yield r
    r.release()


@pytest.fixture(scope="session", params=["egl", "osmesa"])
def any_renderer(request, renderer, osmesa_renderer):
    return renderer if request.param == "egl" else osmesa_renderer


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if IN_CI and report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped in CI, which is not allowed: {report.longrepr}"
