"""The report's document: blocks rendered to Markdown and to self-contained HTML,
and the number formats of its tables (cm, mm, deg, ratios, verdicts).

``report.md`` and ``report.html`` hold the same content; the HTML references
the PNGs relatively and needs nothing else.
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

    # ---- Markdown -------------------------------------------------------
    def markdown(self) -> str:
        out = []
        for block in self.blocks:
            kind = block[0]
            if kind == "h":
                out.append("#" * block[1] + " " + block[2])
            elif kind == "p":
                out.append(block[1])
            elif kind == "ul":
                out.append("\n".join(f"- {item}" for item in block[1]))
            elif kind == "table":
                header, rows = block[1], block[2]
                cell = lambda s: str(s).replace("|", "\\|").replace("\n", " ")  # noqa: E731
                lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
                lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
                out.append("\n".join(lines))
            elif kind == "img":
                alt = block[2].replace("[", "(").replace("]", ")")
                out.append(f"![{alt}]({block[1]})\n\n*{block[2]}*")
            elif kind == "pre":
                out.append("```\n" + block[1] + "\n```")
        return "\n\n".join(out) + "\n"

    # ---- HTML -----------------------------------------------------------
    @staticmethod
    def _inline(text: str) -> str:
        text = html.escape(str(text), quote=False)
        text = re.sub(r"`([^`]+)`", r"<code>\1</code>", text)
        text = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", text)
        text = re.sub(r"(?<![\w*])\*([^*]+)\*(?![\w*])", r"<em>\1</em>", text)
        text = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", r'<a href="\2">\1</a>', text)
        return text

    def html(self, title: str) -> str:
        body = []
        for block in self.blocks:
            kind = block[0]
            if kind == "h":
                level = block[1]
                anchor = re.sub(r"[^a-z0-9]+", "-", block[2].lower()).strip("-")
                body.append(f'<h{level} id="{anchor}">{self._inline(block[2])}</h{level}>')
            elif kind == "p":
                body.append(f"<p>{self._inline(block[1])}</p>")
            elif kind == "ul":
                body.append("<ul>" + "".join(f"<li>{self._inline(i)}</li>" for i in block[1]) + "</ul>")
            elif kind == "table":
                header, rows = block[1], block[2]
                head = "".join(f"<th>{self._inline(h)}</th>" for h in header)
                lines = "".join("<tr>" + "".join(f"<td>{self._inline(c)}</td>" for c in row) + "</tr>" for row in rows)
                body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{lines}</tbody></table>")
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
        )
        return (
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{style}</style>\n</head>\n<body>\n"
            + "\n".join(body)
            + "\n</body>\n</html>\n"
        )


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


def fmt_pass(value) -> str:
    return "-" if value is None else ("pass" if value else "**FAIL**")


def fmt_list(values) -> str:
    if not values:
        return "-"
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"
