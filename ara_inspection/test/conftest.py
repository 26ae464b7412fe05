"""ara_inspection tests: make the shared helper module importable (pytest runs --import-mode=importlib)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
