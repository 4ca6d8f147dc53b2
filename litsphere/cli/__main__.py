import sys

from litsphere.cli import main

sys.exit(main())
