"""Build the API reference, a static HTML site, from the numpydoc docstrings (pdoc; nothing is published).

    python docs/build_reference.py OUT      # then open OUT/index.html

``./dev docs`` runs it into ``out/reference``; ``tests/test_docs.py`` builds it into a temporary folder.
The root ``studio`` module is left out (its names are imported lazily, which pdoc cannot follow): its API
is ``studio.client``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def modules() -> list[str]:
    """Every module and package of ``studio/`` but the root and ``__main__`` (pdoc would not descend into
    a package's modules that its ``__all__`` leaves out)."""
    names = []
    for path in sorted((ROOT / "studio").rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "__init__" else parts
        if len(parts) > 1 and not any(p.startswith("_") for p in parts):
            names.append(".".join(parts))
    return names


def build(out: Path) -> None:
    """Write the site to ``out``."""
    os.environ["MUJOCO_GL"] = "disable"  # no OpenGL context: the studio draws with viser, not MuJoCo
    import pdoc
    import pdoc.render

    pdoc.render.configure(docformat="numpy", footer_text="RbD Studio API reference")
    pdoc.pdoc(*modules(), output_directory=out)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    build(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/reference"))
