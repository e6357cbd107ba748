import sys

from slipmj.cli import main

sys.exit(main())
