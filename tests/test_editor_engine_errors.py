"""The GUI test runner fails a test whenever the ImGui Test Engine reports a failure.

Engine failures (an item that cannot be found, say) do not raise inside the test function: the
engine records them and ignores every later operation. ``run_editor`` must turn that record into
a failure, or a GUI test whose clicks miss would pass without testing anything.
"""

from __future__ import annotations

import pytest
from editor_helpers import copy_demo, run_editor

from litsphere import Project

pytestmark = pytest.mark.gui


def test_a_click_on_a_missing_item_fails_the_run(display, tmp_path):
    def body(ctx, app):
        ctx.set_ref("Inspector")
        ctx.item_click("No such button")

    with pytest.raises(RuntimeError, match="test failed"):
        run_editor(Project.load(copy_demo(tmp_path)), body)


def test_an_assertion_in_the_test_function_fails_the_run(display, tmp_path):
    def body(ctx, app):
        assert app.state.project is None, "the editor has a project"

    with pytest.raises(AssertionError, match="the editor has a project"):
        run_editor(Project.load(copy_demo(tmp_path)), body)
