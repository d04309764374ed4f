"""python -m turbojav OUT_DIR: the study report (same as python -m turbojav.report)."""
import sys

from .report import main

sys.exit(main())
