"""Sphinx directive ``mrcontrol-output``: run a snippet at build time, show what it prints.

Every figure of the docs that comes from a simulation is produced this way, so
the pages cannot drift from the code::

    .. mrcontrol-output::

       import mrcontrol
       print(mrcontrol.paper.paper_table())

The snippet's source is shown above its output (``:hide-code:`` hides it).
The snippets of one page run in page order in one namespace, as the cells of
a notebook do, so a page can build an example step by step. A snippet that
raises fails the build.
"""

import contextlib
import io

from docutils import nodes
from docutils.parsers.rst import Directive, directives


class MrcontrolOutput(Directive):
    has_content = True
    option_spec = {"hide-code": directives.flag}

    def run(self):
        code = "\n".join(self.content)
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            exec(compile(code, f"<{self.state.document.current_source}>", "exec"),
                 self._namespace())
        result = []
        if "hide-code" not in self.options:
            source = nodes.literal_block(code, code)
            source["language"] = "python"
            result.append(source)
        output = buffer.getvalue().rstrip("\n")
        block = nodes.literal_block(output, output)
        block["language"] = "text"
        result.append(block)
        return result

    def _namespace(self):
        """The page's namespace (Sphinx clears ``temp_data`` after each page)."""
        env = getattr(self.state.document.settings, "env", None)
        if env is None:
            return {}
        return env.temp_data.setdefault("mrcontrol_output_namespace", {})


def setup(app):
    app.add_directive("mrcontrol-output", MrcontrolOutput)
    return {"parallel_read_safe": True, "version": "1"}
