"""The suite runs the optimiser's problem variants (heading, turning, statics) on
interpreted evaluations: the same functions, without compiling each for minutes on a
machine (CI) that has none cached. The plain problems stay compiled."""

import os

os.environ.setdefault("PTINTO_OPT_COMPILE_VARIANTS", "0")
