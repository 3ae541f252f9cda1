"""A report as ONE self-contained HTML page: the markdown rendered, every figure and the episode video inside it.

The page is for a reader who was sent one file (an e-mail attachment, a CI artefact): it opens in a browser with
nothing beside it. Images and videos the markdown links by a path relative to the report become ``data:`` URIs
(a PNG or GIF as an ``<img>``, an MP4 as a ``<video>`` that plays in place), so the page never fetches anything. The
markdown is the same text ``report.md`` holds, so the two cannot say different things.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

import markdown

from physlearn.atomic import write_text

#: Media types of the files a report embeds, by suffix.
MEDIA_TYPES = {".png": "image/png", ".gif": "image/gif", ".jpg": "image/jpeg", ".svg": "image/svg+xml"}
VIDEO_TYPES = {".mp4": "video/mp4", ".webm": "video/webm"}

#: An image tag and its ``src``; a link to a video (or an animated GIF), as python-markdown writes them.
_IMG = re.compile(r"<img\b[^>]*>")
_SRC = re.compile(r'\bsrc="([^"]*)"')
_VIDEO_LINK = re.compile(r'<a href="([^"]+\.(?:mp4|webm|gif))">([^<]*)</a>', re.IGNORECASE)

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 70rem; margin: 2rem auto; padding: 0 1rem; line-height: 1.45;
       color: #222; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.25rem; margin-top: 2.2rem; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.9rem; display: block; overflow-x: auto; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: left; vertical-align: top; }
th { background: #f3f3f3; } tr:nth-child(even) td { background: #fafafa; }
img, video { max-width: 100%; height: auto; display: block; margin: 0.5rem 0; }
blockquote { border-left: 4px solid #c90; background: #fff8e6; margin: 1rem 0; padding: 0.4rem 1rem; }
pre { background: #f6f6f6; padding: 0.75rem; overflow-x: auto; font-size: 0.8rem; }
code { font-size: 0.9em; }
"""


def _data_uri(path: Path, media_type: str) -> str:
    return f"data:{media_type};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _local(base: Path, target: str) -> Path | None:
    """The file ``target`` names relative to ``base`` (an absolute path as given); None for a URL or no file."""
    if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.IGNORECASE):
        return None
    path = base / html.unescape(target)
    return path if path.is_file() else None


def embed_media(body: str, base: Path) -> str:
    """``body`` (HTML) with its local images and linked videos inlined as data URIs; other links stay."""

    def image(match: re.Match) -> str:
        tag = match.group(0)
        src = _SRC.search(tag)
        path = _local(base, src.group(1)) if src else None
        media_type = MEDIA_TYPES.get(path.suffix.lower()) if path else None
        if media_type is None:
            return tag
        return tag[: src.start(1)] + _data_uri(path, media_type) + tag[src.end(1) :]

    def video(match: re.Match) -> str:
        href, text = match.groups()
        path = _local(base, href)
        if path is None:
            return match.group(0)
        suffix = path.suffix.lower()
        if suffix in MEDIA_TYPES:  # an animated GIF is an image to the browser
            return f'<img alt="{text}" src="{_data_uri(path, MEDIA_TYPES[suffix])}" />'
        uri = _data_uri(path, VIDEO_TYPES[suffix])
        return f'<video controls loop muted playsinline preload="auto" src="{uri}" title="{text}"></video>'

    return _VIDEO_LINK.sub(video, _IMG.sub(image, body))


def render_html(markdown_text: str, title: str, base: str | Path) -> str:
    """The whole page for ``markdown_text`` (files it links resolved against ``base``)."""
    body = markdown.markdown(markdown_text, extensions=["tables", "fenced_code"], output_format="html")
    body = embed_media(body, Path(base))
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n"
    )


def write_html(path: str | Path, markdown_text: str, title: str) -> Path:
    """Write the self-contained page of ``markdown_text`` to ``path`` (atomically); its files lie beside ``path``."""
    path = Path(path)
    return write_text(path, render_html(markdown_text, title, path.parent))
