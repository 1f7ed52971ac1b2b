"""Sphinx directive ``mrcontrol-output``: run a snippet at build time, show what it prints.

Every figure of the docs that comes from a simulation is produced this way, so
the pages cannot drift from the code::

    .. mrcontrol-output::

       import mrcontrol
       print(mrcontrol.paper.paper_table())

The snippet's source is shown above its output (``:hide-code:`` hides it).
A snippet that raises fails the build, and so does one that uses a deprecated
name of mrcontrol.
"""

import contextlib
import io
import warnings

from docutils import nodes
from docutils.parsers.rst import Directive, directives


class MrcontrolOutput(Directive):
    has_content = True
    option_spec = {"hide-code": directives.flag}

    def run(self):
        code = "\n".join(self.content)
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer), warnings.catch_warnings():
            warnings.filterwarnings("error", message=r"mrcontrol\.", category=DeprecationWarning)
            exec(compile(code, f"<{self.state.document.current_source}>", "exec"), {})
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


def setup(app):
    app.add_directive("mrcontrol-output", MrcontrolOutput)
    return {"parallel_read_safe": True, "version": "1"}
