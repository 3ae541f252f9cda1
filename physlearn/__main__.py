import sys

from physlearn.cli.main import entry

sys.exit(entry())
