import sys

from physlearn.cli.main import main

sys.exit(main())
