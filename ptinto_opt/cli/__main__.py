"""``python -m ptinto_opt.cli``: the ``ptinto-opt`` command."""

import sys

from ptinto_opt.cli.main import main

sys.exit(main())
