"""`python -m sphcli.cli`: the sphwave command line."""
import sys

from . import main

sys.exit(main())
