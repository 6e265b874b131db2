"""``python -m drake_qmpc.cli``: the ``qmpc`` command."""

import sys

from drake_qmpc.cli import main

sys.exit(main())
