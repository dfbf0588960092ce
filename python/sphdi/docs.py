"""Pages of doc/ that the make targets fill: a generated block between two marker
lines, the prose around it written by hand."""
from pathlib import Path


def fill_block(doc, begin, end, body):
    """Replace what stands between the lines ``begin`` and ``end`` of the file
    ``doc`` with ``body``; the rest of the page is kept as it is."""
    text = Path(doc).read_text()
    if begin not in text or end not in text:
        raise ValueError(f"{doc} has no generated block ('{begin}' ... '{end}') to fill")
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1]
    Path(doc).write_text(f"{head}{begin}\n{body.rstrip()}\n{end}{tail}")
