import sys

from benchmark.app.cli import main

sys.exit(main())
