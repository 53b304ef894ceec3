"""``python -m ptinto_opt.cli``: the ``ptinto-opt`` command."""

import sys

from .main import main

sys.exit(main())
