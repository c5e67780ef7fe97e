"""The README's Python code runs as written (from the repository's root, as its paths assume)."""
import contextlib
import io
import os
import pathlib
import re

SOURCE = pathlib.Path(os.environ["BBN_SOURCE_DIR"])


def python_blocks():
    text = (SOURCE / "README.md").read_text()
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_the_readme_has_python_code_and_it_runs(monkeypatch):
    blocks = python_blocks()
    assert blocks, "README.md has no ```python block"
    monkeypatch.chdir(SOURCE)
    for code in blocks:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, "README.md", "exec"), {})
        # It prints rho, the spectrum's shape and a tone PSNR (dB): the values bbn promises.
        words = out.getvalue().split()
        assert words, "the README's Python code printed nothing"
        assert 0.74 < float(words[0]) < 0.8, out.getvalue()
        assert 15 < float(words[-1]) < 40, out.getvalue()
