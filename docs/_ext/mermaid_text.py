"""A ``mermaid`` directive that renders the diagram's source as preformatted text.

sphinxcontrib-mermaid draws diagrams in the browser with mermaid.js from a CDN, and its pip
package does not ship mermaid.js: the site must view without network, so a ```mermaid fence
(MyST ``myst_fence_as_directive``) is shown as its (readable) source, captioned as such.
"""

from __future__ import annotations

from docutils import nodes
from docutils.parsers.rst import Directive, directives


class MermaidText(Directive):
    has_content = True
    optional_arguments = 1
    final_argument_whitespace = True
    option_spec = {"caption": directives.unchanged, "name": directives.unchanged, "align": directives.unchanged,
                   "zoom": directives.flag, "config": directives.unchanged}

    def run(self):
        text = "\n".join(self.content)
        block = nodes.literal_block(text, text, language="text")
        block["classes"].append("mermaid-source")
        caption = self.options.get("caption", "diagram (mermaid source)")
        container = nodes.container("", classes=["literal-block-wrapper"], literal_block=True)
        container += nodes.caption(caption, "", nodes.Text(caption))
        container += block
        self.add_name(container)
        return [container]


def setup(app):
    app.add_directive("mermaid", MermaidText)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
