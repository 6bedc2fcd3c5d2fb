r'''Escaping free text for the generated sources: one layer for each place it lands.

The templates (``templates/*.j2``) pass every text that comes from a model — its title,
name, the kernels' descriptions, the package folder's name — through one of these Jinja2
filters (registered by :func:`symbio.codegen.emit._env`):

- ``c_comment``: inside a C block comment: one line (:func:`symbio.model.text.one_line`),
  comment ends and starts broken up, no trigraph ``??`` and no backslash at the end (a
  line splice), so the text can neither end the comment nor continue it onto the next
  line;
- ``py_comment``: in a Python ``#`` comment: one line;
- ``py_text``: inside a triple-double-quoted Python string (a docstring): one line,
  backslashes and double quotes escaped, so the string's value is the text itself and it
  can neither end the string nor form an escape sequence.

>>> c_comment("x */ __attribute__((constructor)) void f(void) {} /* \\")
'x * / __attribute__((constructor)) void f(void) {} / *'
>>> print(py_text('t""" + __import__("os").system("id") + """ \\N'))
t\"\"\" + __import__(\"os\").system(\"id\") + \"\"\" \\N
'''

from __future__ import annotations

from symbio.model.text import one_line

__all__ = ["FILTERS", "TEXT_LIMIT", "c_comment", "py_comment", "py_text"]

#: free text longer than this is cut (with …) where it lands in generated sources
TEXT_LIMIT = 500


def c_comment(text: object) -> str:
    """``text`` safe inside a C block comment (see the module docstring)."""
    out = one_line(text, TEXT_LIMIT)
    while "*/" in out or "/*" in out or "??" in out:
        out = out.replace("*/", "* /").replace("/*", "/ *").replace("??", "? ?")
    return out.rstrip("\\ ")


def py_comment(text: object) -> str:
    """``text`` safe in a Python ``#`` comment: one line."""
    return one_line(text, TEXT_LIMIT)


def py_text(text: object) -> str:
    """``text`` safe inside a triple-double-quoted (not raw) Python string literal."""
    return one_line(text, TEXT_LIMIT).replace("\\", "\\\\").replace('"', '\\"')


#: the filters of the code templates, by name
FILTERS = {"c_comment": c_comment, "py_comment": py_comment, "py_text": py_text}
