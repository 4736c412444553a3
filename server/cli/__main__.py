"""``python -m parlance.server.cli``: the `parlance` command, as the tests and benchmarks start it."""

import sys

from parlance.server.cli.main import main

sys.exit(main())
