"""Where sewt's own files live, for an editable checkout and an installed wheel alike.

In both layouts `codegen/`, `templates/` and `target_c/` sit side by side (the repo
root, or `site-packages/sewt/`), so one expression finds them.
"""

from pathlib import Path

import sewt.codegen

ROOT = Path(sewt.codegen.__file__).resolve().parent.parent
CODEGEN = ROOT / "codegen"
TEMPLATES = ROOT / "templates"
TARGET_C = ROOT / "target_c"
DESIGNS = CODEGEN / "designs"
DEFAULT_BUILD = Path("build")
