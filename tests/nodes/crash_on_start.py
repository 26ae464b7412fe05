"""A node that dies during start-up, to test that the harness reports it (with its output)."""

import sys

print("crash_on_start: refusing to start on purpose", flush=True)
sys.exit(3)
