"""The report's document: blocks rendered to Markdown and to self-contained HTML,
and the number formats of its tables (cm, mm, deg, ratios, verdicts, gains,
gain margins).

``report.md`` and ``report.html`` hold the same content; the HTML references
the PNGs relatively and needs nothing else. :meth:`Document.toc` places a
table of contents of the level-2 headings (linked to their sections in both
renderings). Verdicts are words ("pass", "FAIL", "reproduced", "NOT
reproduced"), so they read in print and in Markdown; the HTML colours them
too (classes ``pass`` and ``fail``: a table cell holding one verdict, or a
bold verdict in the text; ``truncated``, in amber, for a target a shortened
run did not finish: neither pass nor FAIL).

A report is several pages (``report.md`` and one page per study, the gains
and each committed sweep: :mod:`shipcrane_drake.report.pages`). A link to
another page is written ``[text](page:STEM)`` or ``[text](page:STEM#Heading
text)``; it renders as ``STEM.md#<the heading's Markdown anchor>`` in
Markdown and ``STEM.html#<its HTML id>`` in HTML, so both renderings link
within themselves. :meth:`Document.details` is a block shown folded in
HTML (``<details>``) and as a plain table in Markdown.
"""

import html
import math
import re


class Document:
    """A list of blocks, rendered to Markdown and to self-contained HTML."""

    def __init__(self):
        self.blocks = []

    def heading(self, level: int, text: str):
        self.blocks.append(("h", level, text))

    def para(self, text: str):
        self.blocks.append(("p", text))

    def bullets(self, items: list[str]):
        if items:
            self.blocks.append(("ul", list(items)))

    def table(self, header: list[str], rows: list[list[str]]):
        if rows:
            self.blocks.append(("table", header, rows))

    def image(self, path: str, caption: str):
        self.blocks.append(("img", path, caption))

    def code(self, text: str):
        self.blocks.append(("pre", text))

    def details(self, summary: str, header: list[str], rows: list[list[str]]):
        """A long table folded under ``summary`` (HTML ``<details>``; Markdown: the summary, then the table)."""
        if rows:
            self.blocks.append(("details", summary, header, rows))

    def toc(self, title: str = "Contents", level: int = 2):
        """A table of contents here: a heading ``title`` and a link to every heading of ``level``."""
        self.blocks.append(("toc", level, title))

    # ---- Anchors and the contents -----------------------------------------
    def _anchors(self, style) -> dict:
        """Block index -> a unique anchor of each heading (and of each contents' title)."""
        anchors, seen = {}, {}
        for i, block in enumerate(self.blocks):
            if block[0] in ("h", "toc"):
                base = style(block[2]) or "section"
                count = seen.get(base, 0)
                seen[base] = count + 1
                anchors[i] = base if count == 0 else f"{base}-{count}"
        return anchors

    def contents(self) -> list[tuple[str, str]]:
        """(heading text, HTML anchor) of every entry of the table of contents."""
        levels = [b[1] for b in self.blocks if b[0] == "toc"]
        anchors = self._anchors(html_anchor)
        return [(block[2], anchors[i]) for i, block in enumerate(self.blocks)
                if levels and block[0] == "h" and block[1] == levels[0]]

    # ---- Markdown -------------------------------------------------------
    def markdown(self) -> str:
        out = []
        anchors = self._anchors(github_anchor)
        for block in self.blocks:
            kind = block[0]
            if kind == "h":
                out.append("#" * block[1] + " " + block[2])
            elif kind == "toc":
                entries = [f"- [{b[2]}](#{anchors[i]})" for i, b in enumerate(self.blocks)
                           if b[0] == "h" and b[1] == block[1]]
                out.append("#" * block[1] + " " + block[2] + "\n\n" + "\n".join(entries))
            elif kind == "p":
                out.append(block[1])
            elif kind == "ul":
                out.append("\n".join(f"- {item}" for item in block[1]))
            elif kind in ("table", "details"):
                header, rows = block[-2], block[-1]
                cell = lambda s: str(s).replace("|", "\\|").replace("\n", " ")  # noqa: E731
                lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
                lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
                out.append(("" if kind == "table" else block[1] + ":\n\n") + "\n".join(lines))
            elif kind == "img":
                alt = block[2].replace("[", "(").replace("]", ")")
                out.append(f"![{alt}]({block[1]})\n\n*{block[2]}*")
            elif kind == "pre":
                out.append("```\n" + block[1] + "\n```")
        return page_links("\n\n".join(out) + "\n", "md")

    # ---- HTML -----------------------------------------------------------
    @staticmethod
    def _inline(text: str) -> str:
        text = html.escape(page_links(str(text), "html"), quote=False)
        text = re.sub(r"`([^`]+)`", r"<code>\1</code>", text)
        text = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", text)
        text = re.sub(r"(?<![\w*])\*([^*]+)\*(?![\w*])", r"<em>\1</em>", text)
        text = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", r'<a href="\2">\1</a>', text)
        for word, kind in VERDICT_CLASSES.items():
            text = text.replace(f"<strong>{word}</strong>", f'<strong class="{kind}">{word}</strong>')
        return text

    @classmethod
    def _cell(cls, text) -> str:
        kind = VERDICT_CLASSES.get(str(text).strip().strip("*"))
        return f'<td class="{kind}">' if kind else "<td>"

    def html(self, title: str) -> str:
        body = []
        anchors = self._anchors(html_anchor)
        for index, block in enumerate(self.blocks):
            kind = block[0]
            if kind == "h":
                level = block[1]
                body.append(f'<h{level} id="{anchors[index]}">{self._inline(block[2])}</h{level}>')
            elif kind == "toc":
                level = block[1]
                entries = "".join(f'<li><a href="#{anchors[i]}">{self._inline(b[2])}</a></li>'
                                  for i, b in enumerate(self.blocks) if b[0] == "h" and b[1] == level)
                body.append(f'<nav class="toc" aria-label="{html.escape(block[2], quote=True)}">'
                            f'<h{level} id="{anchors[index]}">{self._inline(block[2])}</h{level}><ul>{entries}</ul></nav>')
            elif kind == "p":
                body.append(f"<p>{self._inline(block[1])}</p>")
            elif kind == "ul":
                body.append("<ul>" + "".join(f"<li>{self._inline(i)}</li>" for i in block[1]) + "</ul>")
            elif kind in ("table", "details"):
                header, rows = block[-2], block[-1]
                head = "".join(f"<th>{self._inline(h)}</th>" for h in header)
                lines = "".join("<tr>" + "".join(f"{self._cell(c)}{self._inline(c)}</td>" for c in row) + "</tr>" for row in rows)
                table = f"<table><thead><tr>{head}</tr></thead><tbody>{lines}</tbody></table>"
                body.append(table if kind == "table" else
                            f"<details><summary>{self._inline(block[1])}</summary>{table}</details>")
            elif kind == "img":
                src = html.escape(block[1], quote=True)
                body.append(
                    f'<figure><a href="{src}"><img src="{src}" alt="{html.escape(block[2], quote=True)}"></a>'
                    f"<figcaption>{self._inline(block[2])}</figcaption></figure>"
                )
            elif kind == "pre":
                body.append(f"<pre>{html.escape(block[1])}</pre>")
        style = (
            "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}"
            "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}"
            "th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:left;vertical-align:top}"
            "th{background:#eee}tr:nth-child(even) td{background:#fafafa}"
            "img{max-width:100%;border:1px solid #ddd}figure{margin:1.2em 0}figcaption{font-size:0.85em;color:#555}"
            "code,pre{background:#f4f4f4;font-size:0.9em}pre{padding:0.6em;overflow-x:auto}"
            "td.pass,strong.pass{color:#17692f;font-weight:600}td.pass{background:#e6f4ea!important}"
            "td.fail,strong.fail{color:#b3261e;font-weight:700}td.fail{background:#fce8e6!important}"
            "td.truncated,strong.truncated{color:#8a5300;font-weight:600}td.truncated{background:#fff3dc!important}"
            "nav.toc{background:#f7f7f9;border:1px solid #ddd;padding:0.2em 1.2em 0.6em;margin:1em 0}"
            "nav.toc ul{margin:0;padding-left:1.2em}nav.toc h2{font-size:1.1em}"
            "@media print{nav.toc{border:none;background:none}a{color:inherit;text-decoration:none}}"
        )
        return (
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{style}</style>\n</head>\n<body>\n"
            + "\n".join(body)
            + "\n</body>\n</html>\n"
        )


# The verdict words and their HTML class (colour); the words stay, for print.
VERDICT_CLASSES = {"pass": "pass", "FAIL": "fail", "yes": "pass", "no": "fail",
                   "reproduced": "pass", "NOT reproduced": "fail", "truncated": "truncated"}


# The heading may hold balanced parentheses ("... (1361 kg) at pose A").
_PAGE_LINK = re.compile(r"\]\(page:([\w.-]+)(?:#((?:[^()]|\([^()]*\))*))?\)")


def page_links(text: str, kind: str) -> str:
    """Resolves ``[text](page:STEM#Heading)`` links for a rendering (``kind``: "md" or "html")."""
    def resolve(match):
        stem, heading = match.group(1), match.group(2)
        anchor = "" if not heading else "#" + (github_anchor(heading) if kind == "md" else html_anchor(heading))
        return f"]({stem}.{kind}{anchor})"

    return _PAGE_LINK.sub(resolve, text)


def html_anchor(text: str) -> str:
    """The HTML id of a heading: lower case, runs of other characters as one '-'."""
    return re.sub(r"[^a-z0-9]+", "-", str(text).lower()).strip("-")


def github_anchor(text: str) -> str:
    """The anchor a code host (GitHub) gives a Markdown heading: lower case, punctuation
    dropped, each space a '-'."""
    text = re.sub(r"[`*_\[\]()]", "", str(text).lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


# --------------------------------------------------------------------------
# Numbers
# --------------------------------------------------------------------------
def is_finite(value) -> bool:
    """A number, and finite."""
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def fmt_cm(value) -> str:
    return "-" if value is None or not is_finite(value) else f"{100 * value:.2f} cm"


def fmt_mm(value) -> str:
    return "-" if value is None or not is_finite(value) else f"{1000 * value:.2f} mm"


def fmt_deg(value) -> str:
    return "-" if value is None or not is_finite(value) else f"{value:.2f} deg"


def fmt_ratio(value) -> str:
    return "-" if value is None else f"{value:.2f}x"


def fmt_pass(value, truncated: bool = False) -> str:
    """pass / **FAIL** / - (not judged); "truncated" for a target the run did not finish."""
    if truncated:
        return "truncated"
    return "-" if value is None else ("pass" if value else "**FAIL**")


def fmt_list(values) -> str:
    if not values:
        return "-"
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def fmt_number(value) -> str:
    """A gain or an inertia: six significant digits."""
    return "-" if value is None or not is_finite(value) else f"{value:.6g}"


def fmt_gain_margin(value) -> str:
    """A gain margin (a factor) in dB: "inf" for a loop that never goes unstable that way, "none" for 0."""
    if value is None:
        return "-"
    if math.isinf(value):
        return "inf"
    if value <= 0:
        return "none"
    return f"{20 * math.log10(value):.1f} dB"
